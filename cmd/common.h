// lensmap CLI — what every subcommand shares: registration, error reporting, exit codes.
#pragma once

#include <CLI/CLI.hpp>
#include <glm/vec3.hpp>

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/sequence.h"
#include "io/image.h"
#include "nearfield/bake.h"
#include "render/renderer.h"
#include "render/run_estimate.h"
#include "scenefile/scene_file.h"

namespace lensmap::cli {

// Exit codes, the same for every subcommand.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;  // bad input data, failed check, I/O error
inline constexpr int kExitUsage = 2;    // bad command line

// A subcommand's setup declares its options on `app` (a fresh subcommand) and returns the
// function that runs it once the command line is parsed; that function returns the exit code.
using Runner = std::function<int()>;

Runner SetupTrace(CLI::App& sub);
Runner SetupStability(CLI::App& sub);
Runner SetupCubemap(CLI::App& sub);
Runner SetupRender(CLI::App& sub);
Runner SetupCompare(CLI::App& sub);
Runner SetupFit(CLI::App& sub);
Runner SetupBake(CLI::App& sub);
Runner SetupMerge(CLI::App& sub);
Runner SetupFarm(CLI::App& sub);

// Prints `lensmap ERROR: <command> : <message>` on stderr and returns kExitFailure.
int Fail(std::string_view command, std::string_view message);
// The same for a bad command line: returns kExitUsage.
int FailUsage(std::string_view command, std::string_view message);
// Prints `lensmap WARNING: <command> : <message>` on stderr.
void Warn(std::string_view command, std::string_view message);

// True when stderr is a terminal (progress bars only then).
bool StderrIsTerminal();

// Long work: the estimated wall time above which a command warns before it starts, in seconds
// (LENSMAP_LONG_RUN_SECONDS when set to a number >= 0, else 60).
inline constexpr double kDefaultLongRunSeconds = 60;
double LongRunSeconds();
// "12.3 minutes", "45 s", "2.1 hours".
std::string DurationText(double seconds);
// Warns `command`'s `what` (the scene) when `estimate` is over LongRunSeconds(): the samples,
// where they come from (`detail`: "640x360 pixels x 16384 spp"), the estimated time and how.
void WarnIfLong(std::string_view command, const std::string& what,
                const render::RunEstimate& estimate, scene::RenderModel model,
                const std::string& detail);

// Parses "WxH", each a whole number in 1..max (read in 64 bits: no overflow); false with what
// is wrong in *error ("expected WxH (two whole numbers)" when malformed, "width and height
// must be at least 1", "... at most 32768"; `form` and `names` say what the two are).
bool ParseSize(const std::string& text, long long max, int& width, int& height, std::string* error,
               const std::string& form = "WxH", const std::string& names = "width and height");

// Checks a pixel window X0,Y0,X1,Y1 (exclusive) of a `width` x `height` image in 64 bits
// before a render::Region is made of it: four values, 0 <= X0 < X1 <= width, the same in y.
// False with what is wrong in *error.
bool CheckRegion(const std::vector<int>& region, int width, int height, std::string* error);

// The memory budget of a command: `option` (--memory-limit) when given, else the
// LENSMAP_MEMORY_LIMIT environment variable when set, else kDefaultMemoryLimit. False with a
// message in *error when the one used is malformed.
inline constexpr std::uint64_t kDefaultMemoryLimit = render::kDefaultMemoryBudget;  // 8 GiB
bool MemoryLimit(const std::string& option, std::uint64_t& bytes, std::string* error);

// What the image writer replaced (io::WriteCounts), for a warning: "512 values beyond the
// half-float range clamped to +-65504 (channel Z)".
std::string DescribeCleaned(const io::WriteCounts& counts);

// Parses "X,Y,Z" (three finite numbers); nullopt otherwise.
std::optional<glm::dvec3> ParseVec3(const std::string& text);
// The CLI11 check of an "X,Y,Z" option (ParseVec3).
CLI::Validator Vec3Check();

// The near-field request of a scene's render block (`block`: its near_field) and of a
// --near-field option ("auto", "off", or "" when not given): the option overrides every
// object's mode; without it, the render block's "off" does.
nearfield::NearFieldRequest NearFieldRequestOf(const scene::NearFieldSpec& block,
                                               const std::string& option);

// The curvature cache's options (--no-cache, --cache-dir), as `lensmap fit` has them, and the
// folder they select: none with --no-cache, else --cache-dir, else fit::DefaultCacheDir().
struct CacheOptions {
  bool no_cache = false;
  std::string cache_dir;
};
void AddCacheOptions(CLI::App& sub, CacheOptions* opt);
std::filesystem::path CacheDirOf(const CacheOptions& opt);

// Frame sequences (render --frames, merge --frames). The names `pattern` gives the frames of
// `range` (ExpandFramePattern), in order; false with a message in *error when several frames
// would share one name (a pattern without a frame field).
bool ExpandFrames(const std::string& pattern, const FrameRange& range,
                  std::vector<std::string>& names, std::string* error);
// Whether `path` is a complete output of a render of `full_width` x `full_height` pixels
// covering `region`: a regular file, an EXR read to its end, of that full size and window
// (--skip-existing; a temporary file of the output transaction is never at its name).
bool IsCompleteExr(const std::string& path, int full_width, int full_height,
                   const render::Region& region);
// A SCENE that may be glTF: --gltf-scene N, --camera NAME|N, --environment FILE
// (scenefile::LoadAnyScene).
void AddGltfOptions(CLI::App& sub, scenefile::GltfOptions* opt);
inline constexpr const char* kSceneHelp = "Scene file (JSON) or glTF 2.0 asset (.gltf, .glb)";

// The model names, from the one table (scene::ModelNames), in its order; `raytrace` (the
// reference, not a lens model of the optics core) only when asked for.
std::vector<std::string> CliModelNames(bool with_raytrace);
// "a, b or c", for messages.
std::string NameList(const std::vector<std::string>& names);

// How previews and 8-bit outputs show the render (io/display.h): --exposure EV, --view NAME and,
// with `alpha`, --alpha. CheckDisplayOptions: kExitUsage, with the config's views named, for a
// --view the config does not have; kExitFailure when the config cannot be read.
void AddDisplayOptions(CLI::App& sub, io::DisplayOptions* opt, bool alpha);
int CheckDisplayOptions(std::string_view command, const io::DisplayOptions& opt);

// A progress bar on stderr: "[####   ] done/total <unit>  elapsed  left". Thread-safe, at most
// ten redraws a second, a final newline at done == total. Does nothing when disabled.
class ProgressBar {
 public:
  ProgressBar(bool enabled, std::string unit);
  void Update(std::size_t done, std::size_t total);

 private:
  bool enabled_;
  std::string unit_;
  std::chrono::steady_clock::time_point start_;
  std::mutex mu_;
  double last_ = -1;
};

}  // namespace lensmap::cli
