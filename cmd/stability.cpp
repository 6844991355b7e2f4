// lensmap stability — the built-in sweep of stiff and extreme cases, as a table or JSON.
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "common.h"
#include "optics/stability.h"

namespace lensmap::cli {
namespace {

struct StabilityOptions {
  bool json = false;
  std::string filter;  // only cases whose name contains this
  std::uint64_t seed = optics::kStabilitySeed;
  int threads = 0;
  std::size_t random_rays = optics::kStabilityRandomRays;
  bool quiet = false;
  bool progress = false;
};

nlohmann::json RowJson(const optics::StabilityRow& r) {
  nlohmann::json counts = nlohmann::json::object();
  for (int s = 0; s < optics::kStatusCount; ++s)
    counts[std::string(optics::ToString(optics::Status(s)))] = r.status_counts[s];
  nlohmann::json j = {{"name", r.name},
                      {"model", std::string(optics::ToString(r.model))},
                      {"precision", r.precision},
                      {"rays", r.rays},
                      {"max_error", r.max_error},
                      {"median_error", r.median_error},
                      {"status_counts", counts},
                      {"status_mismatches", r.status_mismatches},
                      {"non_finite", r.non_finite},
                      {"worst_ray", r.worst_ray},
                      {"passed", r.passed}};
  if (r.model == optics::Model::exact) {
    j["max_condition"] = r.max_condition;
    j["max_scaled_error"] = r.max_scaled_error;
  }
  if (r.bound > 0) j["bound"] = r.bound;
  return j;
}

}  // namespace

Runner SetupStability(CLI::App& sub) {
  auto opt = std::make_shared<StabilityOptions>();
  sub.add_flag("--json", opt->json, "Print the report as JSON on stdout");
  sub.add_option("--case", opt->filter,
                 "Run only the cases whose name contains this text (the random sweep: 'random')");
  sub.add_option("--seed", opt->seed, "Seed of the random sweep")->capture_default_str();
  sub.add_option("--random-rays", opt->random_rays, "Rays in each case of the random sweep")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub.add_option("--threads", opt->threads,
                 "Worker threads (0 = all cores); the report does not "
                 "depend on it")
      ->check(CLI::NonNegativeNumber);
  sub.add_flag("--quiet", opt->quiet, "No progress bar");
  sub.add_flag("--progress", opt->progress, "Show the progress bar even when stderr is a pipe");
  sub.footer(
      "Every case runs under every model in float and double, against the same model in long\n"
      "double on the same inputs. Error = max(|dir - dir_ref|, |origin - origin_ref| / scale).\n"
      "Exit status 1 when any output is NaN/Inf or the exact model in double exceeds its bound.");
  return [opt]() -> int {
    std::vector<optics::StabilityCase> cases = optics::StabilityCases();
    for (optics::StabilityCase& c : optics::RandomStabilityCases(opt->seed, opt->random_rays))
      cases.push_back(std::move(c));
    if (!opt->filter.empty()) {
      std::erase_if(cases, [&](const optics::StabilityCase& c) {
        return c.name.find(opt->filter) == std::string::npos;
      });
      if (cases.empty()) return FailUsage("stability", "--case " + opt->filter + ": no such case");
    }
    ProgressBar bar(!opt->quiet && (opt->progress || StderrIsTerminal()), "cases");
    const optics::StabilityReport report = optics::RunStability(
        cases, opt->threads,
        [&bar](std::size_t done, std::size_t total) { bar.Update(done, total); });
    if (opt->json) {
      nlohmann::json j;
      j["cases"] = nlohmann::json::array();
      for (const auto& r : report.rows) j["cases"].push_back(RowJson(r));
      j["rays"] = report.rays;
      j["seed"] = opt->seed;
      j["non_finite"] = report.non_finite;
      j["exact_double_bound"] = optics::kExactDoubleBound;
      j["passed"] = report.passed;
      std::cout << j.dump(2) << std::endl;
    } else {
      std::printf("%-24s %-8s %-6s %6s %6s %6s %6s %6s %6s %4s %10s %10s  %s\n", "case", "model",
                  "prec", "rays", "ok", "tir", "miss", "outd", "mism", "nan", "max_err",
                  "median_err", "");
      for (const auto& r : report.rows) {
        std::printf("%-24s %-8s %-6s %6d %6d %6d %6d %6d %6d %4d %10.3g %10.3g  %s\n",
                    r.name.c_str(), std::string(optics::ToString(r.model)).c_str(),
                    r.precision.c_str(), r.rays, r.status_counts[0], r.status_counts[1],
                    r.status_counts[2], r.status_counts[3], r.status_mismatches, r.non_finite,
                    r.max_error, r.median_error,
                    !r.passed ? "FAILED" : (r.bound > 0 ? "bound ok" : ""));
      }
      std::printf("\nrays: %lld (seed %llu), each under every model in float and double\n",
                  report.rays, static_cast<unsigned long long>(opt->seed));
      std::printf("non-finite outputs: %d; exact model in double bound %.0e: %s\n",
                  report.non_finite, optics::kExactDoubleBound,
                  report.passed ? "passed" : "FAILED");
    }
    if (!report.passed) {
      std::cerr << "lensmap ERROR: stability : the sweep failed (see the rows marked FAILED)"
                << std::endl;
      return kExitFailure;
    }
    return kExitOk;
  };
}

}  // namespace lensmap::cli
