#include "usage.h"

#include <algorithm>
#include <cctype>
#include <utility>

#include "common.h"

namespace lensmap::cli {
namespace {

// The deepest subcommand parsing reached (`app` itself when none).
const CLI::App* DeepestParsed(const CLI::App& app) {
  for (const CLI::App* sub : app.get_subcommands({}))
    if (sub->parsed()) return DeepestParsed(*sub);
  return &app;
}

// The names of `app`'s subcommands, in their order.
std::vector<std::string> SubcommandNames(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::App* sub : app.get_subcommands({})) names.push_back(sub->get_name());
  return names;
}

// Every name an option of `app` answers to: --long and -s.
std::vector<std::string> OptionNames(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::Option* o : app.get_options()) {
    if (o->get_positional()) continue;
    for (const std::string& n : o->get_lnames()) names.push_back("--" + n);
    for (const std::string& n : o->get_snames()) names.push_back("-" + n);
  }
  return names;
}

bool IsOptionLike(const std::string& arg) {
  return arg.size() > 1 && arg[0] == '-' && !std::isdigit(static_cast<unsigned char>(arg[1])) &&
         arg[1] != '.';
}

// The words of argv after `app`'s own name (everything after argv[0] for the top level).
std::vector<std::string> ArgsAfter(const CLI::App& app, int argc, const char* const* argv) {
  std::vector<std::string> path;  // the subcommand names from the top
  for (const CLI::App* a = &app; a->get_parent(); a = a->get_parent())
    path.insert(path.begin(), a->get_name());
  std::vector<std::string> args;
  std::size_t matched = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (matched < path.size() && arg == path[matched]) {
      ++matched;
      args.clear();
      continue;
    }
    if (matched == path.size()) args.push_back(arg);
  }
  return args;
}

// "unknown option --sp (did you mean --spp?)" for the first extra that looks like an option,
// else "unexpected argument 'x'".
std::string DescribeExtras(const CLI::App& app, const std::vector<std::string>& extras) {
  for (const std::string& arg : extras) {
    if (!IsOptionLike(arg)) continue;
    const std::string name = arg.substr(0, arg.find('='));
    return "unknown option " + name + DidYouMean(name, OptionNames(app));
  }
  std::string text = extras.size() > 1 ? "unexpected arguments" : "unexpected argument";
  for (const std::string& arg : extras) text += " '" + arg + "'";
  return text;
}

// The choices of a CLI::IsMember message's set "{a,b,c}".
std::vector<std::string> SetItems(const std::string& set) {
  std::vector<std::string> items;
  std::size_t pos = 0;
  while (pos <= set.size()) {
    const std::size_t comma = std::min(set.find(',', pos), set.size());
    if (comma > pos) items.push_back(set.substr(pos, comma - pos));
    pos = comma + 1;
  }
  return items;
}

// No space in `s`, and not empty (a name or a bound in CLI11's messages).
bool OneWord(std::string_view s) {
  return !s.empty() && s.find_first_of(" \t\n") == std::string_view::npos;
}

// "NAME: REST" with NAME one word: the two parts.
bool SplitName(std::string_view text, std::string_view& name, std::string_view& rest) {
  const std::size_t colon = text.find(": ");
  if (colon == std::string_view::npos || !OneWord(text.substr(0, colon))) return false;
  name = text.substr(0, colon);
  rest = text.substr(colon + 2);
  return true;
}

// CLI11's message of an option's value in lensmap's words: "--spp: expected a number in
// 1..65536, got 0", "--model: 'paraxal' is not one of ... (did you mean paraxial?)". Parsed
// by hand: GCC 12's std::regex trips -Wmaybe-uninitialized in the sanitizer build.
std::string Reworded(const std::string& message) {
  const std::string_view whole = message;
  std::string_view name, rest;
  const bool named = SplitName(whole, name, rest);
  // "NAME: Value V not in range LO to HI"
  if (constexpr std::string_view kValue = "Value ", kRange = " not in range ";
      named && rest.substr(0, kValue.size()) == kValue) {
    const std::size_t at = rest.rfind(kRange);
    if (at != std::string_view::npos && at >= kValue.size()) {
      const std::string_view bounds = rest.substr(at + kRange.size());
      const std::size_t to = bounds.find(" to ");
      if (to != std::string_view::npos && OneWord(bounds.substr(0, to)) &&
          OneWord(bounds.substr(to + 4)))
        return std::string(name) + ": expected a number in " + std::string(bounds.substr(0, to)) +
               ".." + std::string(bounds.substr(to + 4)) + ", got " +
               std::string(rest.substr(kValue.size(), at - kValue.size()));
    }
  }
  // "NAME: V not in {A,B,...}"
  if (constexpr std::string_view kIn = " not in {"; named && !rest.empty() && rest.back() == '}') {
    const std::size_t at = rest.rfind(kIn);
    if (at != std::string_view::npos) {
      const std::string value(rest.substr(0, at));
      const std::vector<std::string> items =
          SetItems(std::string(rest.substr(at + kIn.size(), rest.size() - at - kIn.size() - 1)));
      return std::string(name) + ": '" + value + "' is not one of " + NameList(items) +
             DidYouMean(value, items);
    }
  }
  // "Could not convert: NAME = V"
  if (constexpr std::string_view kConvert = "Could not convert: ";
      whole.substr(0, kConvert.size()) == kConvert) {
    const std::string_view tail = whole.substr(kConvert.size());
    const std::size_t space = tail.find(' ');
    if (space != std::string_view::npos && space > 0 && tail.substr(space, 3) == " = ")
      return std::string(tail.substr(0, space)) + ": expected a number, got '" +
             std::string(tail.substr(space + 3)) + "'";
  }
  // "NAME: File does not exist: PATH"
  if (constexpr std::string_view kFile = "File does not exist: ";
      named && rest.substr(0, kFile.size()) == kFile)
    return std::string(name) + ": not found: '" + std::string(rest.substr(kFile.size())) +
           "' (no such file)";
  // Otherwise CLI11's own words, lower-case after the option's name ("--region: at least 4
  // required but received 2").
  std::string text = message;
  const std::size_t colon = text.find(": ");
  const std::size_t first = colon == std::string::npos ? 0 : colon + 2;
  if (first < text.size() && std::isupper(static_cast<unsigned char>(text[first])) &&
      (first + 1 >= text.size() || std::islower(static_cast<unsigned char>(text[first + 1]))))
    text[first] = char(std::tolower(static_cast<unsigned char>(text[first])));
  return text;
}

}  // namespace

std::size_t EditDistance(std::string_view a, std::string_view b) {
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= n; ++i)
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[n][m];
}

std::vector<std::string> CloseMatches(std::string_view word,
                                      const std::vector<std::string>& candidates) {
  const std::size_t dashes = std::min(word.find_first_not_of('-'), word.size());
  const std::size_t letters = word.size() - dashes;
  const std::size_t limit = letters <= 3 ? 1 : 2;
  std::vector<std::pair<std::size_t, std::string>> close;
  for (const std::string& c : candidates) {
    if (c == word) continue;
    std::size_t d = EditDistance(word, c);
    if (letters >= 2 && c.size() > word.size() && c.compare(0, word.size(), word) == 0)
      d = std::min<std::size_t>(d, 1);
    if (d <= limit && d < letters) close.emplace_back(d, c);
  }
  std::stable_sort(close.begin(), close.end(),
                   [](const auto& x, const auto& y) { return x.first < y.first; });
  // Only the nearest: "--tiel" means --tile (one transposition), not also --view (two edits).
  std::vector<std::string> out;
  for (const auto& [d, c] : close)
    if (d == close.front().first && out.size() < 3 &&
        std::find(out.begin(), out.end(), c) == out.end())
      out.push_back(c);
  return out;
}

std::string DidYouMean(std::string_view word, const std::vector<std::string>& candidates) {
  const std::vector<std::string> close = CloseMatches(word, candidates);
  return close.empty() ? "" : " (did you mean " + NameList(close) + "?)";
}

std::string CommandOf(const CLI::App& app) {
  std::string name;
  for (const CLI::App* a = DeepestParsed(app); a->get_parent(); a = a->get_parent())
    name = a->get_name() + (name.empty() ? "" : " " + name);
  return name.empty() ? "lensmap" : name;
}

int ReportParseError(const CLI::App& app, const CLI::ParseError& e, int argc,
                     const char* const* argv) {
  const CLI::App& at = *DeepestParsed(app);
  const std::string command = CommandOf(app);
  const std::vector<std::string> args = ArgsAfter(at, argc, argv);
  std::string message;
  const std::vector<std::string> subs = SubcommandNames(at);
  if (!subs.empty() && at.get_subcommands().empty()) {
    // A subcommand was needed here and none was given (or it was misspelt).
    const auto word = std::find_if(args.begin(), args.end(),
                                   [](const std::string& a) { return !IsOptionLike(a); });
    if (word != args.end()) {
      const std::string meant = DidYouMean(*word, subs);
      message = "unknown subcommand '" + *word + "'" +
                (!meant.empty() ? meant : " (one of " + NameList(subs) + ")");
    } else if (!args.empty())
      message = "unknown option " + args.front().substr(0, args.front().find('=')) +
                DidYouMean(args.front(), OptionNames(at)) + "; a subcommand is required (" +
                NameList(subs) + ")";
    else
      message = "a subcommand is required: " + NameList(subs) + " (lensmap --help)";
  } else if (dynamic_cast<const CLI::ExtrasError*>(&e)) {
    std::vector<std::string> extras = at.remaining();
    if (extras.empty()) extras = app.remaining(true);
    message = DescribeExtras(at, extras);
  } else if (dynamic_cast<const CLI::RequiredError*>(&e)) {
    message = Reworded(e.what()) + " (lensmap " + command + " --help lists the options)";
  } else {
    message = Reworded(e.what());
  }
  Fail(command, message);
  return kExitUsage;
}

}  // namespace lensmap::cli
