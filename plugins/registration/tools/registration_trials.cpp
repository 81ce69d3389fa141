// mspipe_registration_trials: the seeded synthetic registration statistics of
// docs/registration.md. Prints one summary line (and one line per trial with --verbose).
//
//   mspipe_registration_trials [--case partial|lookalike|sparse] [--chain global_icp|global|icp|global_p2p]
//       [--trials N] [--seed S] [--field-seed F] [--max-noise MM] [--labels] [--voxel MM] [--smoothing F]
//       [--candidates K] [--hypotheses H] [--fpfh F] [--iterations N] [--verify N] [--mutual] [--no-iss]
//       [--verbose]
#include <cstdlib>
#include <iostream>
#include <string>

#include "registration_trials.hpp"

using namespace mspipe::registration;
using namespace mspipe::registration::testing;

namespace {

[[noreturn]] void usage(const std::string& problem) {
  std::cerr << "mspipe_registration_trials: " << problem
            << "\nusage: mspipe_registration_trials [--case partial|lookalike|sparse] "
               "[--chain global_icp|global|icp|global_p2p] [--trials N] [--seed S] [--field-seed F] "
               "[--max-noise MM] [--labels] [--voxel MM] [--smoothing F] [--normal-factor F] [--icp-model-voxel MM] "
               "[--candidates K] [--hypotheses H] "
               "[--fpfh F] [--iterations N] [--verify N] [--mutual] [--no-iss] [--verbose]\n";
  std::exit(2);
}

double number(const std::string& flag, const char* text) {
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  if (end == text || *end != '\0') usage("'" + std::string(text) + "' is not a number (" + flag + ")");
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  TrialConfig c;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> const char* {
      if (i + 1 >= argc) usage(a + " needs a value");
      return argv[++i];
    };
    if (a == "--case") {
      const std::string v = value();
      if (v == "partial")
        c.scenario = TrialCase::kPartialView;
      else if (v == "lookalike")
        c.scenario = TrialCase::kLookAlike;
      else if (v == "sparse")
        c.scenario = TrialCase::kSparseMap;
      else
        usage("unknown case '" + v + "'");
    } else if (a == "--chain") {
      const std::string v = value();
      if (v == "global_icp")
        c.chain = TrialChain::kGlobalIcp;
      else if (v == "global")
        c.chain = TrialChain::kGlobalOnly;
      else if (v == "icp")
        c.chain = TrialChain::kIcpOnly;
      else if (v == "global_p2p")
        c.chain = TrialChain::kGlobalPointToPoint;
      else
        usage("unknown chain '" + v + "'");
    } else if (a == "--trials") {
      c.trials = static_cast<int>(number(a, value()));
    } else if (a == "--seed") {
      c.seed = static_cast<std::uint32_t>(number(a, value()));
    } else if (a == "--field-seed") {
      c.field_seed = static_cast<std::uint32_t>(number(a, value()));
    } else if (a == "--max-noise") {
      c.max_noise = number(a, value());
    } else if (a == "--labels") {
      c.labels = true;
    } else if (a == "--voxel") {
      c.voxel = number(a, value());
    } else if (a == "--smoothing") {
      c.smoothing_factor = number(a, value());
    } else if (a == "--normal-factor") {
      c.normal_factor = number(a, value());
    } else if (a == "--icp-model-voxel") {
      c.icp_model_voxel = number(a, value());
    } else if (a == "--candidates") {
      c.global.candidates = static_cast<int>(number(a, value()));
    } else if (a == "--hypotheses") {
      c.global.hypotheses = static_cast<int>(number(a, value()));
    } else if (a == "--fpfh") {
      c.global.fpfh_radius_factor = number(a, value());
    } else if (a == "--iterations") {
      c.global.ransac_iterations = static_cast<int>(number(a, value()));
    } else if (a == "--verify") {
      c.global.verify_iterations = static_cast<int>(number(a, value()));
    } else if (a == "--mutual") {
      c.global.mutual = true;
    } else if (a == "--no-iss") {
      c.global.use_iss = false;
    } else if (a == "--verbose") {
      c.verbose = true;
    } else {
      usage("unknown argument '" + a + "'");
    }
  }
  if (c.trials < 1) usage("--trials must be >= 1");
  if (const auto problem =
          [&] {
            GlobalOptions g = c.global;
            g.voxel_size = c.voxel;
            return g.validate();
          }();
      !problem.empty())
    usage(problem);
  const TrialFigures f = run_trials(c);
  std::cout << summary(f) << "\n";
  return 0;
}
