// lensmap — one executable; each subcommand is one file in cmd/ (render.cpp, bake.cpp, ...)
// whose Setup function, declared in common.h, adds its options and returns its runner. main
// registers them, runs the one parsed, and turns a failed write of the standard output or an
// uncaught exception into an error.
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <map>

#include "common.h"
#include "help.h"
#include "usage.h"

namespace {

struct Entry {
  const char* name;
  const char* description;
  lensmap::cli::Runner (*setup)(CLI::App&);
};

constexpr Entry kSubcommands[] = {
    {"render", "Render a scene file to an EXR", lensmap::cli::SetupRender},
    {"bake", "Bake the near field's distance probes of a scene into a folder",
     lensmap::cli::SetupBake},
    {"trace", "Trace raw rays (JSON Lines) through a lens with any model",
     lensmap::cli::SetupTrace},
    {"stability", "Sweep stiff and extreme cases; check every model for NaN and error bounds",
     lensmap::cli::SetupStability},
    {"cubemap", "Convert, mirror and rotate environment maps", lensmap::cli::SetupCubemap},
    {"compare", "Measure every refraction model against the ray-traced reference",
     lensmap::cli::SetupCompare},
    {"fit", "Fit per-vertex curvature and the object's lens from a mesh", lensmap::cli::SetupFit},
    {"merge", "Paste render --region crops into whole frames", lensmap::cli::SetupMerge},
    {"farm", "Render frame sequences on a cluster's scheduler (slurm)", lensmap::cli::SetupFarm},
};

}  // namespace

namespace {

int Main(int argc, char** argv) {
  CLI::App app{"lensmap: refraction through glass as cheap as a reflection lookup"};
  app.set_version_flag("--version", std::string("lensmap ") + LENSMAP_VERSION);
  app.require_subcommand(1);
  app.formatter(lensmap::cli::HelpFormatter());
  lensmap::cli::PrepareHelp(app);
  std::map<const CLI::App*, lensmap::cli::Runner> runners;
  for (const Entry& e : kSubcommands) {
    CLI::App* sub = app.add_subcommand(e.name, e.description);
    runners[sub] = e.setup(*sub);
    lensmap::cli::ArrangeHelp(*sub, e.name);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return lensmap::cli::ReportParseError(app, e, argc, argv);
  }
  for (const auto& [sub, run] : runners) {
    if (sub->parsed()) {
      try {
        const int code = run();
        // Standard output is an output too: a failed write (a full disk, /dev/full) fails.
        errno = 0;
        std::cout.flush();
        if (code == lensmap::cli::kExitOk && (!std::cout || std::fflush(stdout) != 0))
          return lensmap::cli::Fail(sub->get_name(),
                                    std::string("cannot write the standard output: ") +
                                        (errno ? std::strerror(errno) : "the write failed"));
        return code;
      } catch (const std::exception& e) {
        return lensmap::cli::Fail(sub->get_name(), std::string("internal error: ") + e.what());
      }
    }
  }
  return lensmap::cli::kExitUsage;
}

}  // namespace

int main(int argc, char** argv) {
  // (What a subcommand throws is caught in Main; this catches what setting up the command line
  // throws, such as an allocation failure.)
  try {
    return Main(argc, argv);
  } catch (const std::exception& e) {
    return lensmap::cli::Fail("lensmap", std::string("internal error: ") + e.what());
  } catch (...) {
    return lensmap::cli::Fail("lensmap", "internal error");
  }
}
