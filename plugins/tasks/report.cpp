#include "report.hpp"

#include "mspipe/artifact.hpp"

namespace mspipe::tasks {

void report_procedure(const Supervisor& s, const std::string& outcome, StageContext& ctx,
                      const std::string& target_state, const std::string& csv_file) {
  ctx.metric("outcome", outcome);
  ctx.metric("transitions", static_cast<double>(s.transition_count()));
  ctx.metric("resets", static_cast<double>(s.reset_count()));
  if (!s.started()) {
    ctx.warn("the procedure never started: no input arrived");
    return;
  }
  ctx.metric("final_state", s.current_name());
  ctx.metric("duration_s", (s.finished() ? s.finish_time() : s.now()) - s.start_time());
  for (const auto& [state, t] : s.first_entries()) ctx.metric("entered." + state + "_s", t - s.start_time());
  if (!target_state.empty()) {
    const auto it = s.first_entries().find(target_state);
    if (it != s.first_entries().end())
      ctx.metric("time_to_target_s", it->second - s.start_time());
    else
      ctx.warn("target_state '" + target_state + "' was never entered");
  }
  if (!csv_file.empty()) write_file_atomically(ctx.artifact_path(csv_file), transitions_csv(s.log()));
}

void gate_outcome(StageContext& ctx, const std::string& expected, const std::string& outcome) {
  if (!expected.empty() && expected != outcome) ctx.fail_quality_gate("outcome " + outcome + ", expected " + expected);
}

void add_report_params(StageSpec& spec) {
  spec.param(ParamSpec::text("expect_outcome", "")
                 .one_of({"", "success", "failure", "incomplete"})
                 .help("quality gate on the outcome; empty: none"))
      .param(ParamSpec::text("target_state", "").help("state path whose first entry is time_to_target_s"))
      .param(ParamSpec::artifact("transitions_file", "transitions.csv").help("artifact: the transition log; empty: none"));
}

}  // namespace mspipe::tasks
