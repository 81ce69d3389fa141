#include "mspipe/runtime/runner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <iostream>
#include <mutex>
#include <sstream>
#include <thread>

#include "mspipe/error.hpp"
#include "mspipe/runtime/run_folder.hpp"
#include "mspipe/statistics.hpp"

namespace mspipe {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

struct RunState;

struct InPort {
  bool connected = false;
  bool latched = false;
  bool eos = false;
  std::deque<Packet> queue;  // streaming inputs
  Packet value;              // latched inputs: the last value
  bool has_value = false;
};

class NodeRuntime;

struct Link {
  NodeRuntime* to;
  std::size_t port;
};

// One node while a pipeline runs: its stage, its input queues and its context.
class NodeRuntime final : public StageContext {
 public:
  // The stage goes first: its destructor may still use this context.
  ~NodeRuntime() override { stage.reset(); }

  NodeRuntime(RunState& run, const PipelineNode& node) : run_(run), decl(node), outputs(node.stage->spec) {
    outputs.set_resolved_types(node.output_types);
    const auto& inputs = node.stage->spec.inputs();
    in.resize(inputs.size());
    for (std::size_t p = 0; p < inputs.size(); ++p) in[p].latched = inputs[p].latched();
    tick_holder.resize(inputs.size());
    tick.assign(inputs.size(), nullptr);
    links.resize(node.stage->spec.outputs().size());
    is_source = node.stage->spec.is_source();
  }

  // --- StageContext ---
  const std::string& node_name() const override { return decl.name; }
  fs::path artifact_path(const std::string& file_name) const override;
  void metric(const std::string& name, double value) override { set_metric(name, value); }
  void metric(const std::string& name, const std::string& value) override { set_metric(name, value); }
  void info(const std::string& message) override;
  void warn(const std::string& message) override;
  void expect_items(std::uint64_t total) override { expected.store(total); }
  void fail_quality_gate(const std::string& why) override;
  bool stop_requested() const override;
  const ExtensionCatalog& extensions() const override;

  // --- scheduling, all with `mutex` held in parallel mode ---
  bool ready() const {
    bool any_connected = false, any_stream = false;
    for (const auto& p : in) {
      if (!p.connected) continue;
      any_connected = true;
      if (p.latched) {
        if (!p.eos || !p.has_value) return false;
      } else {
        any_stream = true;
        if (p.queue.empty()) return false;
      }
    }
    if (!any_connected) return false;
    return any_stream || !latched_tick_done;
  }
  bool exhausted() const {
    if (closed) return true;
    bool any_connected = false, any_stream = false;
    for (const auto& p : in) {
      if (!p.connected) continue;
      any_connected = true;
      if (p.latched) {
        if (p.eos && !p.has_value) return true;
      } else {
        any_stream = true;
        if (p.eos && p.queue.empty()) return true;
      }
    }
    if (!any_connected) return true;
    return !any_stream && latched_tick_done;
  }
  void take_tick() {
    bool any_stream = false;
    for (std::size_t p = 0; p < in.size(); ++p) {
      InPort& port = in[p];
      if (!port.connected) {
        tick[p] = nullptr;
      } else if (port.latched) {
        tick[p] = &port.value;
      } else {
        any_stream = true;
        ++consumed;
        tick_holder[p] = std::move(port.queue.front());
        port.queue.pop_front();
        tick[p] = &tick_holder[p];
      }
    }
    if (!any_stream) latched_tick_done = true;
  }
  std::uint64_t queued_items() const {
    std::uint64_t n = 0;
    for (const auto& p : in) n += p.queue.size();
    return n;
  }

  template <class V>
  void set_metric(const std::string& name, V value) {
    std::lock_guard<std::mutex> lock(metrics_mutex);
    for (auto& [k, v] : stage_metrics)
      if (k == name) {
        v = std::move(value);
        return;
      }
    stage_metrics.emplace_back(name, std::move(value));
  }

  RunState& run_;
  const PipelineNode& decl;
  std::shared_ptr<Stage> stage;
  Outputs outputs;
  std::vector<InPort> in;
  std::vector<std::vector<Link>> links;          // per output
  std::vector<std::vector<Packet>*> unconsumed;  // per output, when kept and unlinked
  std::vector<Packet> tick_holder;
  std::vector<const Packet*> tick;
  bool is_source = false;
  bool latched_tick_done = false;
  bool closed = false;  // takes no more input
  bool done = false;    // finished (sequential bookkeeping)

  std::mutex mutex;
  std::condition_variable data_cv;   // the node: an item or end of stream arrived
  std::condition_variable space_cv;  // its producers: a queue has room again

  std::vector<float> times_ms;
  double finish_ms = 0;
  // Streaming packets received and taken into ticks: their difference, the
  // items dropped, is the same in both modes (arrival timing does not matter).
  std::uint64_t received = 0, consumed = 0;
  std::size_t index = 0;                   // in pipeline order
  std::atomic<std::uint64_t> items{0};     // items emitted (sources)
  std::atomic<std::uint64_t> expected{0};  // declared by the source
  std::mutex metrics_mutex;
  std::vector<std::pair<std::string, MetricValue>> stage_metrics;
};

struct RunState {
  const Pipeline& pipeline;
  const Registry& registry;
  const RunOptions& options;
  bool parallel = false;
  std::ostream& log;
  std::mutex log_mutex;
  std::vector<std::unique_ptr<NodeRuntime>> nodes;  // pipeline order

  std::atomic<bool> aborted{false};
  std::mutex failure_mutex;
  RunResult::Status failure = RunResult::Status::kOk;
  std::string failed_node, failure_message;
  // The failure came after a stop request: a consequence of the interrupt (a
  // stage finishing without the data it was cut off from), not the outcome.
  bool failure_after_stop = false;
  std::vector<std::pair<std::size_t, std::string>> gates;  // node index, message

  RunState(const Pipeline& p, const Registry& r, const RunOptions& o)
      : pipeline(p), registry(r), options(o), log(o.log ? *o.log : std::cerr) {}

  void fail(const NodeRuntime& node, RunResult::Status status, const std::string& message) {
    {
      std::lock_guard<std::mutex> lock(failure_mutex);
      if (failure == RunResult::Status::kOk) {
        failure = status;
        failed_node = node.decl.name;
        failure_message = message;
        failure_after_stop = stop_requested();
      }
    }
    aborted = true;
    for (auto& n : nodes) {
      std::lock_guard<std::mutex> lock(n->mutex);
      n->data_cv.notify_all();
      n->space_cv.notify_all();
    }
  }
  bool stop_requested() const { return options.stop && options.stop->load(); }
};

fs::path NodeRuntime::artifact_path(const std::string& file_name) const {
  // Artifacts stay inside --out (the contract): never an absolute name or one that climbs out with "..".
  const fs::path name = fs::path(file_name).lexically_normal();
  if (name.is_absolute() || (!name.empty() && *name.begin() == "..")) {
    throw ConfigError("artifact '" + file_name +
                      "' is not inside the run's output folder (--out): give a relative name without '..'");
  }
  const fs::path base = run_.options.out_dir.empty() ? fs::current_path() : run_.options.out_dir;
  if (run_.options.folder) run_.options.folder->record(name);
  return base / file_name;
}
void NodeRuntime::info(const std::string& message) {
  if (run_.options.quiet) return;
  std::lock_guard<std::mutex> lock(run_.log_mutex);
  run_.log << decl.name << ": " << message << '\n';
}
void NodeRuntime::warn(const std::string& message) {
  std::lock_guard<std::mutex> lock(run_.log_mutex);
  run_.log << decl.name << ": warning: " << message << '\n';
}
void NodeRuntime::fail_quality_gate(const std::string& why) {
  std::lock_guard<std::mutex> lock(run_.failure_mutex);
  run_.gates.emplace_back(index, decl.name + ": " + why);
}
bool NodeRuntime::stop_requested() const { return run_.stop_requested(); }

const ExtensionCatalog& NodeRuntime::extensions() const { return run_.registry; }

// Runs stage code, turning every exception into a recorded failure.
template <class F>
bool guarded(RunState& run, NodeRuntime& node, const char* phase, F&& f) {
  try {
    f();
    return true;
  } catch (const DataError& e) {
    run.fail(node, RunResult::Status::kDataError, e.what());
  } catch (const ConfigError& e) {
    run.fail(node, RunResult::Status::kConfigError, e.what());
  } catch (const std::exception& e) {
    run.fail(node, RunResult::Status::kStageFailed, std::string(phase) + ": " + e.what());
  } catch (...) {
    run.fail(node, RunResult::Status::kStageFailed, std::string(phase) + ": unknown exception");
  }
  return false;
}

void push(RunState& run, NodeRuntime& to, std::size_t port, const Packet& packet) {
  std::unique_lock<std::mutex> lock(to.mutex, std::defer_lock);
  if (run.parallel) lock.lock();
  InPort& ip = to.in[port];
  if (!ip.latched) ++to.received;
  if (to.closed) return;
  if (ip.latched) {
    ip.value = packet;
    ip.has_value = true;
    return;
  }
  if (run.parallel && ip.queue.size() >= run.options.queue_capacity) {
    // Wait for room only while the consumer can make progress without us;
    // otherwise (it waits on another input) queue past the bound, so that
    // graphs whose inputs run at different rates cannot deadlock.
    to.space_cv.wait(
        lock, [&] { return run.aborted || to.closed || ip.queue.size() < run.options.queue_capacity || !to.ready(); });
    if (run.aborted || to.closed) return;
  }
  const bool was_ready = to.ready();
  ip.queue.push_back(packet);
  if (run.parallel && !was_ready) to.data_cv.notify_one();
}

void end_of_stream(RunState& run, NodeRuntime& node) {
  for (auto& links : node.links)
    for (const Link& l : links) {
      std::unique_lock<std::mutex> lock(l.to->mutex, std::defer_lock);
      if (run.parallel) lock.lock();
      l.to->in[l.port].eos = true;
      if (run.parallel) {
        l.to->data_cv.notify_all();
        l.to->space_cv.notify_all();
      }
    }
}

void deliver(RunState& run, NodeRuntime& node) {
  for (std::size_t o = 0; o < node.outputs.port_count(); ++o) {
    auto& emitted = node.outputs.emitted(o);
    if (emitted.empty()) continue;
    for (const Packet& p : emitted) {
      for (const Link& l : node.links[o]) push(run, *l.to, l.port, p);
      if (node.unconsumed[o]) node.unconsumed[o]->push_back(p);
    }
    emitted.clear();
  }
}

// One process() call, timed. Returns false when the run must stop.
bool step(RunState& run, NodeRuntime& node, Flow& flow) {
  const Inputs inputs(node.decl.stage->spec, node.tick.data());
  const auto t0 = Clock::now();
  const bool ok = guarded(run, node, "process", [&] { flow = node.stage->process(inputs, node.outputs); });
  node.times_ms.push_back(std::chrono::duration<float, std::milli>(Clock::now() - t0).count());
  if (!ok) return false;
  if (node.is_source && !node.outputs.empty()) node.items.fetch_add(1, std::memory_order_relaxed);
  deliver(run, node);
  return !run.aborted;
}

void finish_node(RunState& run, NodeRuntime& node) {
  node.done = true;
  {
    std::unique_lock<std::mutex> lock(node.mutex, std::defer_lock);
    if (run.parallel) lock.lock();
    node.closed = true;
    for (auto& p : node.in) p.queue.clear();
    if (run.parallel) node.space_cv.notify_all();
  }
  for (const auto& p : node.in)
    if (p.connected && p.latched && !p.has_value)
      node.warn("a latched input received no value, so no item was processed");
  const auto t0 = Clock::now();
  if (!guarded(run, node, "finish", [&] { node.stage->finish(node.outputs); })) return;
  node.finish_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  deliver(run, node);
  end_of_stream(run, node);
}

void run_sequential(RunState& run) {
  const auto& order = run.pipeline.topological_order;
  while (!run.aborted) {
    bool progress = false;
    for (int i : order) {
      NodeRuntime& node = *run.nodes[i];
      if (node.done || run.aborted) continue;
      Flow flow = Flow::kContinue;
      if (node.is_source) {
        if (!run.stop_requested()) {
          if (!step(run, node, flow)) return;
        } else {
          flow = Flow::kEndOfStream;
        }
        progress = true;
        if (flow == Flow::kEndOfStream) finish_node(run, node);
        continue;
      }
      while (node.ready() && flow == Flow::kContinue) {
        node.take_tick();
        if (!step(run, node, flow)) return;
        progress = true;
      }
      if (flow == Flow::kEndOfStream || node.exhausted()) {
        finish_node(run, node);
        progress = true;
      }
    }
    if (!progress) break;
  }
}

void node_thread(RunState& run, NodeRuntime& node) {
  Flow flow = Flow::kContinue;
  if (node.is_source) {
    while (!run.aborted && !run.stop_requested() && flow == Flow::kContinue)
      if (!step(run, node, flow)) return;
  } else {
    while (flow == Flow::kContinue) {
      std::unique_lock<std::mutex> lock(node.mutex);
      node.data_cv.wait(lock, [&] { return run.aborted || node.ready() || node.exhausted(); });
      if (run.aborted) return;
      if (!node.ready()) break;  // exhausted
      node.take_tick();
      lock.unlock();
      node.space_cv.notify_all();
      if (!step(run, node, flow)) return;
    }
  }
  if (!run.aborted) finish_node(run, node);
}

void run_parallel(RunState& run) {
  std::vector<std::thread> threads;
  threads.reserve(run.nodes.size());
  for (auto& n : run.nodes) threads.emplace_back([&run, &node = *n] { node_thread(run, node); });
  for (auto& t : threads) t.join();
}

std::string json_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out;
}

}  // namespace

std::string json_quote(const std::string& text) { return "\"" + json_escape(text) + "\""; }

std::string metrics_json(const std::vector<std::pair<std::string, MetricValue>>& metrics) {
  std::ostringstream os;
  os << "{\n";
  for (std::size_t i = 0; i < metrics.size(); ++i) {
    os << "  \"" << json_escape(metrics[i].first) << "\": ";
    if (const double* d = std::get_if<double>(&metrics[i].second)) {
      if (std::isfinite(*d)) {
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.9g", *d);
        os << buf;
      } else {
        os << "null";  // JSON has no NaN or infinity
      }
    } else {
      os << '"' << json_escape(std::get<std::string>(metrics[i].second)) << '"';
    }
    os << (i + 1 < metrics.size() ? ",\n" : "\n");
  }
  os << "}\n";
  return os.str();
}

RunResult run_pipeline(const Pipeline& pipeline, const Registry& registry, const RunOptions& options) {
  RunState run(pipeline, registry, options);
  run.parallel = !options.sequential;
  RunResult result;
  const auto t_start = Clock::now();

  if (!options.out_dir.empty()) fs::create_directories(options.out_dir);

  // Build the runtime graph.
  for (const auto& decl : pipeline.nodes) {
    if (!decl.stage) throw UsageError("run_pipeline: node '" + decl.name + "' has an unknown stage type");
    run.nodes.push_back(std::make_unique<NodeRuntime>(run, decl));
    run.nodes.back()->index = run.nodes.size() - 1;
    if (auto lib = registry.library_handle(*decl.stage)) result.libraries.push_back(std::move(lib));
  }
  for (const auto& e : pipeline.edges) {
    run.nodes[e.from]->links[e.from_index].push_back({run.nodes[e.to].get(), static_cast<std::size_t>(e.to_index)});
    run.nodes[e.to]->in[e.to_index].connected = true;
  }
  for (auto& n : run.nodes) {
    n->unconsumed.assign(n->links.size(), nullptr);
    if (options.keep_unconsumed)
      for (std::size_t o = 0; o < n->links.size(); ++o)
        if (n->links[o].empty())
          n->unconsumed[o] = &result.unconsumed[n->decl.name + "." + n->decl.stage->spec.outputs()[o].name];
  }

  // Create and configure every stage before any data flows; report all failures.
  std::vector<std::string> config_problems;
  RunResult::Status config_status = RunResult::Status::kOk;
  for (auto& n : run.nodes) {
    try {
      n->stage = registry.create(*n->decl.stage);
      n->stage->attach_context(n.get());
      n->stage->configure(n->decl.params);
    } catch (...) {
      std::string what = "unknown exception";
      bool data = false, config = false;
      try {
        throw;
      } catch (const DataError& e) {
        data = true;
        what = e.what();
      } catch (const ConfigError& e) {
        config = true;
        what = e.what();
      } catch (const std::exception& e) {
        what = e.what();
      } catch (...) {
      }
      const auto status = data     ? RunResult::Status::kDataError
                          : config ? RunResult::Status::kConfigError
                                   : RunResult::Status::kStageFailed;
      if (config_status == RunResult::Status::kOk || status == RunResult::Status::kDataError) config_status = status;
      if (result.failed_node.empty()) result.failed_node = n->decl.name;
      config_problems.push_back("node '" + n->decl.name + "' (" + n->decl.type + "): configure: " + what);
    }
  }

  std::thread progress_thread;
  std::mutex progress_mutex;
  std::condition_variable progress_cv;
  bool progress_stop = false;
  auto frames = [&] {
    std::uint64_t done = 0, total = 0;
    for (auto& n : run.nodes)
      if (n->is_source) {
        done = std::max(done, n->items.load());
        total = std::max(total, n->expected.load());
      }
    return std::make_pair(done, total);
  };

  if (config_problems.empty()) {
    if (options.progress) {
      progress_thread = std::thread([&] {
        std::unique_lock<std::mutex> lock(progress_mutex);
        while (!progress_cv.wait_for(lock, std::chrono::duration<double>(options.progress_interval_s),
                                     [&] { return progress_stop; })) {
          auto [done, total] = frames();
          options.progress(done, total, std::chrono::duration<double>(Clock::now() - t_start).count());
        }
      });
    }
    if (run.parallel)
      run_parallel(run);
    else
      run_sequential(run);
    {
      std::lock_guard<std::mutex> lock(progress_mutex);
      progress_stop = true;
    }
    progress_cv.notify_all();
    if (progress_thread.joinable()) progress_thread.join();
  }
  const double wall_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  const auto [frames_done, frames_total] = frames();
  if (options.progress && config_problems.empty()) options.progress(frames_done, frames_total, wall_s);

  // Outcome.
  if (!config_problems.empty()) {
    result.status = config_status;
    for (const auto& p : config_problems) result.message += (result.message.empty() ? "" : "\n") + p;
  } else if (run.failure != RunResult::Status::kOk && !run.failure_after_stop) {
    result.status = run.failure;
    result.failed_node = run.failed_node;
    result.message = run.failure_message;
  } else if (run.stop_requested()) {
    result.status = RunResult::Status::kInterrupted;
    if (run.failure != RunResult::Status::kOk)
      result.message = "after the interrupt, node '" + run.failed_node + "': " + run.failure_message;
  } else if (!run.gates.empty()) {
    result.status = RunResult::Status::kQualityGateFailed;
    std::stable_sort(run.gates.begin(), run.gates.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });  // same order in both modes
    for (const auto& g : run.gates) result.message += (result.message.empty() ? "" : "\n") + g.second;
  }

  static const char* kStatusNames[] = {"ok",           "stage_failed",        "data_error",
                                       "config_error", "quality_gate_failed", "interrupted"};
  auto& m = result.metrics;
  m.emplace_back("run.status", std::string(kStatusNames[static_cast<int>(result.status)]));
  m.emplace_back("run.mode", std::string(run.parallel ? "parallel" : "sequential"));
  m.emplace_back("run.wall_s", wall_s);
  m.emplace_back("run.frames", static_cast<double>(frames_done));
  for (auto& n : run.nodes) {
    const std::string& name = n->decl.name;
    // Items: what a source produced, or how many times a node processed.
    const auto items = n->is_source ? n->items.load() : static_cast<std::uint64_t>(n->times_ms.size());
    m.emplace_back(name + ".items", static_cast<double>(items));
    // The contract gives every node both keys: 0 for one that processed nothing.
    const std::vector<double> times(n->times_ms.begin(), n->times_ms.end());
    m.emplace_back(name + ".time_ms_median", times.empty() ? 0.0 : percentile(times, 0.5));
    m.emplace_back(name + ".time_ms_p95", times.empty() ? 0.0 : percentile(times, 0.95));
    m.emplace_back(name + ".finish_ms", n->finish_ms);
    if (const std::uint64_t dropped = n->received - n->consumed; dropped > 0 && config_problems.empty()) {
      m.emplace_back(name + ".dropped_items", static_cast<double>(dropped));
      // After a failure the drops are its consequence: a warning would come before, and hide, the error.
      if (run.failure == RunResult::Status::kOk || run.failure_after_stop)
        n->warn(std::to_string(dropped) +
                " items were dropped: one input ended while others still had items (streaming inputs are zipped, "
                "one item from each per call)");
    }
    std::lock_guard<std::mutex> lock(n->metrics_mutex);
    for (auto& [k, v] : n->stage_metrics) m.emplace_back(name + "." + k, v);
  }
  // Stages go before the registry that holds their libraries (it outlives us).
  run.nodes.clear();
  return result;
}

}  // namespace mspipe
