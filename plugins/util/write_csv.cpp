#include <iomanip>

#include "mspipe/artifact.hpp"
#include "mspipe/payloads/scalar.hpp"
#include "mspipe/plugin.hpp"

namespace mspipe::util {
namespace {

// Buffers the stream and writes it at end of stream, atomically.
class WriteCsv : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("util.write_csv", "Writes a scalar stream to a CSV artifact (timestamp,value)")
        .input<Scalar>("in", "values")
        .param(ParamSpec::artifact("file", "values.csv").help("artifact name in the run's output folder"));
  }
  void configure(const Params& p) override {
    file_ = p.text("file");
    context().artifact_path(file_);  // refuses a name outside --out before any data flows
  }
  Flow process(const Inputs& in, Outputs&) override {
    rows_.emplace_back(in.timestamp("in"), in.get<Scalar>(std::size_t{0})->value);
    return Flow::kContinue;
  }
  void finish(Outputs&) override {
    AtomicFile f(context().artifact_path(file_));
    f.stream() << "timestamp,value\n" << std::setprecision(12);
    for (const auto& [t, v] : rows_) f.stream() << t << ',' << v << '\n';
    f.commit();
    context().metric("rows", static_cast<double>(rows_.size()));
  }

 private:
  std::string file_;
  std::vector<std::pair<double, double>> rows_;
};

}  // namespace
}  // namespace mspipe::util

MSPIPE_STAGE(mspipe::util::WriteCsv)
