// lensmap merge — the region crops of `render --region` pasted into whole frames (the EXR data
// windows, as oiiotool --paste), pixel for pixel the unsplit render.
#include <filesystem>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "common.h"
#include "io/paste.h"

namespace lensmap::cli {
namespace {

constexpr const char* kCommand = "merge";

struct MergeOptions {
  std::vector<std::string> parts;
  std::string output;
  std::string frames;
  bool skip_existing = false;
  bool json = false;
};

// Merges one frame: `parts` into `output`. Returns the exit code.
int MergeFrame(const MergeOptions& opt, std::optional<long> frame,
               const std::vector<std::string>& parts, const std::string& output) {
  nlohmann::ordered_json j;
  if (frame) j["frame"] = *frame;
  j["output"] = output;
  // (A whole frame: its full size is its own.)
  const auto size = io::ProbeImage(output);
  if (opt.skip_existing && size &&
      IsCompleteExr(output, size->width, size->height, {0, 0, size->width, size->height})) {
    j["skipped"] = true;
  } else {
    std::vector<io::Image> images;
    for (const std::string& part : parts) {
      auto img = io::ReadImage(part);
      if (!img) return Fail(kCommand, img.error().message);
      images.push_back(std::move(*img));
    }
    auto merged = io::PasteImages(images, parts);
    if (!merged) return Fail(kCommand, merged.error().message);
    io::WriteOptions wo;
    wo.format = "openexr";
    if (const Status st = io::WriteImage(output, *merged, wo); !st)
      return Fail(kCommand, st.error().message);
    j["parts"] = parts.size();
  }
  if (opt.json) std::cout << j.dump() << std::endl;
  return kExitOk;
}

}  // namespace

Runner SetupMerge(CLI::App& sub) {
  auto opt = std::make_shared<MergeOptions>();
  sub.add_option("PARTS", opt->parts, "The region crops (EXR), together covering the frame")
      ->required();
  sub.add_option("-o,--output", opt->output, "The whole frame (EXR)")->required();
  sub.add_option("--frames", opt->frames,
                 "Merge the frames A-B[xSTEP]: the names are patterns (one digit per # or @, "
                 "%04d)")
      ->type_name("RANGE");
  sub.add_flag("--skip-existing", opt->skip_existing,
               "Leave out a frame whose output is already a complete frame");
  sub.add_flag("--json", opt->json, "Print a JSON line per frame on stdout");
  return [opt]() -> int {
    std::optional<FrameRange> range;
    if (!opt->frames.empty()) {
      auto r = ParseFrameRange(opt->frames);
      if (!r) {
        Fail(kCommand, "--frames " + r.error().message);
        return kExitUsage;
      }
      range = *r;
    }
    // Per frame: its parts and its output.
    std::vector<std::vector<std::string>> parts;
    std::vector<std::string> outputs;
    if (!range) {
      parts.push_back(opt->parts);
      outputs.push_back(opt->output);
    } else {
      std::string error;
      if (!ExpandFrames(opt->output, *range, outputs, &error)) {
        Fail(kCommand, error);
        return kExitUsage;
      }
      parts.resize(outputs.size());
      for (const std::string& pattern : opt->parts) {
        std::vector<std::string> names;
        if (!ExpandFrames(pattern, *range, names, &error)) {
          Fail(kCommand, error);
          return kExitUsage;
        }
        for (std::size_t f = 0; f < names.size(); ++f) parts[f].push_back(names[f]);
      }
    }
    std::vector<std::filesystem::path> outs(outputs.begin(), outputs.end()), ins;
    for (const auto& p : parts) ins.insert(ins.end(), p.begin(), p.end());
    if (const Status st = io::CheckOutputs(outs, ins); !st)
      return Fail(kCommand, st.error().message);
    for (std::size_t f = 0; f < outputs.size(); ++f) {
      const std::optional<long> frame =
          range ? std::optional<long>(range->at(long(f))) : std::nullopt;
      if (int code = MergeFrame(*opt, frame, parts[f], outputs[f]); code != kExitOk) return code;
    }
    return kExitOk;
  };
}

}  // namespace lensmap::cli
