// Runs a validated pipeline: creates and configures every stage, then moves
// packets through the graph, sequentially (deterministic, one thread) or in
// parallel (one thread per node, bounded queues with back-pressure). For
// deterministic stages both modes give the same outputs: every node sees the
// same items in the same order.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <variant>
#include <vector>

#include "mspipe/export.hpp"
#include "mspipe/runtime/pipeline.hpp"

namespace mspipe {

class RunFolder;

struct RunOptions {
  bool sequential = false;
  std::filesystem::path out_dir;  ///< created if missing
  /// The taken output folder (`mspipe run`): every artifact name a stage asks
  /// for is recorded in it, so the next run into the folder replaces it. Null
  /// (tests, embedding): artifacts are written into out_dir unrecorded.
  RunFolder* folder = nullptr;
  bool quiet = false;             ///< only warnings and errors
  /// Packets waiting on one input before its producer blocks (parallel mode).
  std::size_t queue_capacity = 16;
  /// Set (e.g. by a SIGINT handler) to end the sources' streams: the run then
  /// drains, flushes and writes its outputs.
  const std::atomic<bool>* stop = nullptr;
  /// Progress: called about every `progress_interval_s` with items done so far
  /// and the expected total (0 if unknown), and once at the end.
  std::function<void(std::uint64_t done, std::uint64_t total, double elapsed_s)> progress;
  double progress_interval_s = 0.25;
  /// Where stage messages go (default std::cerr).
  std::ostream* log = nullptr;
  /// Keep what is emitted on unconnected outputs in RunResult::unconsumed
  /// (tests and embedding applications; off by default to bound memory).
  bool keep_unconsumed = false;
};

using MetricValue = std::variant<double, std::string>;

struct RunResult {
  enum class Status {
    kOk,
    kStageFailed,        ///< exit 1
    kDataError,          ///< exit 65
    kConfigError,        ///< exit 78 (configure() refused its parameters)
    kQualityGateFailed,  ///< exit 3
    kInterrupted,        ///< stopped by the user, outputs flushed
  };
  Status status = Status::kOk;
  std::string failed_node;  ///< for kStageFailed / kDataError / kConfigError
  std::string message;      ///< what failed, or the failed gates
  /// metrics.json contents, in order: run.*, then per node.
  std::vector<std::pair<std::string, MetricValue>> metrics;
  /// Values emitted on outputs nobody consumes, per "node.port" (tests, embedding).
  std::map<std::string, std::vector<Packet>> unconsumed;
  /// Keeps the plugins that made those values loaded as long as the result lives.
  std::vector<std::shared_ptr<const void>> libraries;
};

/// Runs `pipeline` (which must have no errors). Never throws for stage
/// failures: they are reported in the result.
MSPIPE_API RunResult run_pipeline(const Pipeline& pipeline, const Registry& registry, const RunOptions& options);

/// A JSON string literal, quotes included.
MSPIPE_API std::string json_quote(const std::string& text);

/// metrics.json text: one flat object.
MSPIPE_API std::string metrics_json(const std::vector<std::pair<std::string, MetricValue>>& metrics);

}  // namespace mspipe
