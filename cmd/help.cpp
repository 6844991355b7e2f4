#include "help.h"

#include <algorithm>
#include <cctype>
#include <map>
#include <sstream>
#include <string_view>
#include <vector>

namespace lensmap::cli {
namespace {

constexpr int kColumns = 100;    // the page's width
constexpr int kNameColumn = 30;  // the option names' column, descriptions after it

// The groups, in the order the pages show them; options in none of them are "Other".
constexpr const char* kGroupOrder[] = {"Output", "Quality", "Glass", "Near field", "Environment",
                                       "glTF",   "Frames",  "Slurm", "Other"};

// Where an option goes and what its help shows beyond its own words: `commands` the commands
// it applies to (a comma-separated list, "*" every one), its group, its default when the
// captured value would mislead (the scene's, a sentinel such as 0 or -1; "" shows none), and
// its type name when CLI11's is generic.
struct HelpEntry {
  std::string_view commands, option, group;
  const char* default_text = nullptr;  // nullptr: the captured default
  const char* type = nullptr;          // nullptr: ShownTypeName
};

constexpr std::string_view kScene = "render,compare,bake,farm slurm";
constexpr HelpEntry kEntries[] = {
    {"compare,bake", "output", "Output", nullptr, "DIR"},
    {kScene, "output", "Output", nullptr, "FILE"},
    {"*", "preview", "Output", nullptr, "FILE"},
    {"*", "pixel-type", "Output"},
    {"*", "aov", "Output"},
    {"*", "exposure", "Output"},
    {"*", "view", "Output"},
    {"*", "alpha", "Output"},
    {kScene, "json", "Output"},
    {kScene, "quiet", "Output"},
    {kScene, "progress", "Output"},
    {"compare", "part", "Output"},
    {"farm slurm", "script", "Output"},
    {"render", "spp", "Quality", "the scene's render.spp, else 4"},
    {"render", "tile", "Quality", "the scene's render.tile, else 32"},
    {kScene, "spp", "Quality"},
    {kScene, "threads", "Quality"},
    {kScene, "size", "Quality", "", "WxH"},
    {kScene, "region", "Quality", "", "X0,Y0,X1,Y1"},
    {kScene, "memory-limit", "Quality"},
    {"compare", "runs", "Quality"},
    {kScene, "model", "Glass"},
    {"compare", "models", "Glass", nullptr, "LIST"},
    {"compare", "reference", "Glass"},
    {kScene, "layers", "Glass", ""},
    {kScene, "fresnel-split", "Glass"},
    {kScene, "max-depth", "Glass"},
    {kScene, "no-cache", "Glass"},
    {"*", "cache-dir", "Glass", nullptr, "DIR"},
    {kScene, "near-field", "Near field"},
    {kScene, "near-field-layers", "Near field", "the scene's near_field.layers, else 1"},
    {kScene, "bake", "Near field"},
    {"bake", "face-size", "Near field", ""},
    {kScene, "environment", "Environment"},
    {kScene, "environment-rotate", "Environment"},
    {kScene, "environment-intensity", "Environment"},
    {kScene, "environment-layout", "Environment"},
    {kScene, "gltf-scene", "glTF", ""},
    {kScene, "camera", "glTF", ""},
    {kScene, "fps", "glTF", ""},
    {kScene, "frames", "Frames"},
    {kScene, "frame", "Frames", ""},
    {kScene, "skip-existing", "Frames"},
    {"farm slurm", "chunk", "Frames"},
    {"farm slurm", "regions", "Frames", "", "CxR"},
    {"farm slurm", "work-dir", "Slurm"},
    {"farm slurm", "submit", "Slurm"},
    {"farm slurm", "partition", "Slurm", nullptr, "NAME"},
    {"farm slurm", "time", "Slurm", nullptr, "TIME"},
    {"farm slurm", "cpus-per-task", "Slurm", ""},
    {"farm slurm", "job-name", "Slurm"},
    {"trace", "lens", "", nullptr, "RHO1,RHO2,D,NU"},
    {"fit", "axis", "", nullptr, "X,Y,Z|auto"},
    {"trace", "outside-index", "", nullptr, "NU"},
    {"trace", "rays", "", nullptr, "FILE"},
    {"trace", "lens-file", "", nullptr, "FILE"},
    {"fit", "output", "", nullptr, "FILE"},
    {"fit", "per-vertex", "", nullptr, "FILE"},
    {"cubemap", "output", "", nullptr, "FILE"},
    {"merge", "output", "", nullptr, "FILE"},
    {"stability", "case", "", nullptr, "TEXT"},
};

bool AppliesTo(std::string_view commands, const std::string& command) {
  if (commands == "*") return true;
  std::size_t pos = 0;
  while (pos <= commands.size()) {
    const std::size_t comma = std::min(commands.find(',', pos), commands.size());
    if (commands.substr(pos, comma - pos) == command) return true;
    pos = comma + 1;
  }
  return false;
}

// The first entry for `option` of `command` (the more specific come first in kEntries).
const HelpEntry* EntryOf(const std::string& command, const CLI::Option& option) {
  const std::vector<std::string>& names = option.get_lnames();
  if (names.empty()) return nullptr;
  for (const HelpEntry& e : kEntries)
    if (e.option == names.front() && AppliesTo(e.commands, command)) return &e;
  return nullptr;
}

// What each option shows, found by ArrangeHelp (the formatter sees the options alone).
struct Shown {
  const char* default_text = nullptr;
  const char* type = nullptr;
};
std::map<const CLI::Option*, Shown>& ShownOf() {
  static std::map<const CLI::Option*, Shown> shown;
  return shown;
}

// `text` wrapped to `width` columns, the lines after the first indented by `indent`.
std::string Wrap(const std::string& text, std::size_t width, std::size_t indent) {
  std::istringstream words(text);
  std::string out, line, word;
  while (words >> word) {
    if (!line.empty() && line.size() + 1 + word.size() > width) {
      out += line + "\n" + std::string(indent, ' ');
      line.clear();
    }
    line += (line.empty() ? "" : " ") + word;
  }
  return out + line;
}

bool ContainsDefault(const std::string& text) {
  std::string lower = text;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  return lower.find("default") != std::string::npos;
}

class Formatter : public CLI::Formatter {
 public:
  std::string make_help(const CLI::App* app, std::string name,
                        CLI::AppFormatMode mode) const override {
    if (mode == CLI::AppFormatMode::Sub) return CLI::Formatter::make_help(app, name, mode);
    std::string out = make_description(app) + make_usage(app, name) + make_positionals(app);
    std::vector<std::string> groups(std::begin(kGroupOrder), std::end(kGroupOrder));
    for (const std::string& g : app->get_groups())
      if (std::find(groups.begin(), groups.end(), g) == groups.end()) groups.push_back(g);
    for (const std::string& group : groups) {
      const std::vector<const CLI::Option*> opts = app->get_options(
          [&](const CLI::Option* o) { return o->get_group() == group && o->nonpositional(); });
      if (!opts.empty()) out += make_group(group, false, opts);
    }
    return out + make_subcommands(app, mode) + "\n" + make_footer(app);
  }

  std::string make_option(const CLI::Option* opt, bool is_positional) const override {
    const std::string left = "  " + make_option_name(opt, is_positional) + make_option_opts(opt);
    const std::string desc = make_option_desc(opt);
    const std::size_t indent = kNameColumn;
    std::string out = left;
    if (left.size() + 1 > indent)
      out += "\n" + std::string(indent, ' ');
    else
      out += std::string(indent - left.size(), ' ');
    return out + Wrap(desc, kColumns - indent, indent) + "\n";
  }

  std::string make_subcommand(const CLI::App* sub) const override {
    const std::string left = "  " + sub->get_name();
    return left +
           std::string(kNameColumn - std::min<std::size_t>(left.size(), kNameColumn - 1), ' ') +
           Wrap(sub->get_description(), kColumns - kNameColumn, kNameColumn) + "\n";
  }

  std::string make_option_opts(const CLI::Option* opt) const override {
    if (opt->get_type_size() == 0 || opt->get_positional()) return "";
    std::string out = " " + ShownTypeName(*opt);
    if (opt->get_expected_max() == CLI::detail::expected_max_vector_size) out += " ...";
    return out;
  }

  std::string make_option_desc(const CLI::Option* opt) const override {
    std::string desc = opt->get_description();
    const auto it = ShownOf().find(opt);
    const char* given = it != ShownOf().end() ? it->second.default_text : nullptr;
    std::string def = given ? given : opt->get_default_str();
    if (def == "[]" || def == "{}") def.clear();
    if (opt->get_type_size() != 0 && !opt->get_positional() && !def.empty() &&
        !ContainsDefault(desc))
      desc += " (default " + def + ")";
    if (opt->get_required() && !opt->get_positional()) desc += " (required)";
    for (const CLI::Option* other : opt->get_excludes())
      desc += " (not with " + other->get_name() + ")";
    return desc;
  }
};

}  // namespace

std::string ShownTypeName(const CLI::Option& option) {
  const auto it = ShownOf().find(&option);
  if (it != ShownOf().end() && it->second.type) return it->second.type;
  static const std::map<std::string, std::string> kGeneric = {
      {"INT", "N"},    {"UINT", "N"},     {"FLOAT", "X"},
      {"NUMBER", "X"}, {"TEXT", "VALUE"}, {"BOOLEAN", "BOOL"}};
  std::string full = option.get_type_name();
  const std::size_t colon = full.find(':');
  const auto generic = kGeneric.find(full.substr(0, colon));
  if (generic == kGeneric.end()) {
    // Its own name, with CLI11's range descriptions left out.
    for (const auto& [name, shown] : kGeneric) {
      const std::size_t at = full.find(":" + name + " in [");
      if (at != std::string::npos) return full.substr(0, at);
    }
    return full;
  }
  std::string shown = generic->second;
  // The validators' descriptions: a choice of names, or a name of their own (FILE, SIZE).
  std::size_t pos = colon;
  while (pos != std::string::npos && pos < full.size()) {
    const std::size_t next = full.find(':', pos + 1);
    const std::string desc =
        full.substr(pos + 1, next == std::string::npos ? next : next - pos - 1);
    if (desc.size() > 2 && desc.front() == '{' && desc.back() == '}') {
      shown = desc.substr(1, desc.size() - 2);
      std::replace(shown.begin(), shown.end(), ',', '|');
    } else if (!desc.empty() &&
               desc.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZ") == std::string::npos &&
               kGeneric.count(desc) == 0 && desc != "POSITIVE" && desc != "NONNEGATIVE") {
      shown = desc;
    }
    pos = next;
  }
  return shown;
}

void PrepareHelp(CLI::App& command) {
  command.option_defaults()->always_capture_default();
}

void ArrangeHelp(CLI::App& command, const std::string& path) {
  command.formatter(HelpFormatter());
  const bool grouped = AppliesTo(kScene, path);
  for (CLI::Option* o : command.get_options()) {
    if (o->get_positional()) continue;
    const HelpEntry* e = EntryOf(path, *o);
    if (e) ShownOf()[o] = {e->default_text, e->type};
    if (grouped) o->group(e && !e->group.empty() ? std::string(e->group) : "Other");
  }
  for (CLI::App* sub : command.get_subcommands({})) ArrangeHelp(*sub, path + " " + sub->get_name());
}

std::shared_ptr<CLI::Formatter> HelpFormatter() {
  static const std::shared_ptr<CLI::Formatter> formatter = std::make_shared<Formatter>();
  return formatter;
}

}  // namespace lensmap::cli
