// Help wrapping, examples and "did you mean" of the command line (usage.h).
#include "usage.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <sstream>

#include "bacsim/scenario/scenario.h"

namespace bacsim::cli {
namespace {
namespace fs = std::filesystem;

// One line broken at spaces into lines of at most width columns.
void WrapLine(const std::string& line, size_t width, size_t column, std::string* out) {
  if (line.size() <= width) {
    *out += line + "\n";
    return;
  }
  const size_t lead = line.find_first_not_of(' ');
  const bool two_columns = line.rfind("  ", 0) == 0 && line.size() > column && line[column - 1] == ' ' &&
                           line[column] != ' ' && lead < column;
  const size_t indent = std::min(two_columns ? column : (lead == std::string::npos ? 0 : lead), width / 2);
  std::string rest = line;
  while (rest.size() > width) {
    size_t cut = rest.rfind(' ', width);
    if (cut == std::string::npos || cut <= indent) cut = rest.find(' ', width);  // a long word stays whole
    if (cut == std::string::npos) break;
    *out += rest.substr(0, rest.find_last_not_of(' ', cut) + 1) + "\n";
    const size_t next = rest.find_first_not_of(' ', cut);
    if (next == std::string::npos) return;
    rest = std::string(indent, ' ') + rest.substr(next);
  }
  *out += rest + "\n";
}

class Wrapping : public CLI::Formatter {
 public:
  std::string make_help(const CLI::App* app, std::string name, CLI::AppFormatMode mode) const override {
    return WrapHelp(CLI::Formatter::make_help(app, std::move(name), mode), kHelpWidth, get_column_width());
  }
};

// A command per subcommand that works as written, in this order from an empty folder (simulate
// first: calibrate, fuse, sync, evaluate and sessions use its output; summarize and compare
// the run's, as does power). Each command fits one help line; "with FILE:" is followed by the file's lines,
// indented by four. tests/cli/test_cli_examples.py runs them all.
const std::map<std::string, std::string>& Examples() {
  static const std::map<std::string, std::string> kExamples = {
      {"", "bacsim run paper --out runs/paper --tracks 10     (then: bacsim SUBCOMMAND --help)"},
      {"run",
       "bacsim run paper --out runs/paper --tracks 10\n"
       "  (sequential: bacsim run paper --out runs/seq --until-verdict --look-every 22 --max-tracks 88)"},
      {"sweep", "bacsim sweep paper --out sweeps/scale --set systematic_scale=0,2 --tracks 4"},
      {"summarize", "bacsim summarize runs/paper --no-report"},
      {"power", "bacsim power runs/paper --effect 10 --no-report"},
      {"simulate", "bacsim simulate paper --out sim --tracks 2 --calibration"},
      {"calibrate", "bacsim calibrate sim/calibration --out sim/calib.yaml"},
      {"fuse",
       "bacsim fuse sim/track_000 --calib sim/calib.yaml --out fused\n"
       "  (live, per IMU sample: bacsim fuse sim/track_000 --calib sim/calib.yaml --out live --online)"},
      {"export-kalibr",
       "bacsim export-kalibr sim/track_000 --out kalibr\n"
       "  (then: kalibr_bagcreater --folder kalibr --output-bag track.bag)"},
      {"sync", "bacsim sync sim/track_000/mav0/imu0/data.csv sim/track_000/mav0/imu1/data.csv"},
      {"evaluate",
       "bacsim evaluate sim/track_000 --calibration sim/calibration --out eval --aided-s 5 "
       "--open-loop-s 5\n  (windows of 10 s: a simulated track of `paper` is 15 s long)"},
      {"sessions",
       "bacsim sessions flights.yaml --out pooled --aided-s 5 --open-loop-s 5\n"
       "  with flights.yaml:\n"
       "    sessions:\n"
       "      - {name: day1, calibration: sim/calibration, recordings: [sim/track_000, sim/track_001]}"},
      {"noise", "bacsim noise paper --imu 0 --seconds 600 --out imu0.csv"},
      {"compare",
       "bacsim compare runs/paper runs/paper-new\n  (runs/paper-new: the same `bacsim run` after a "
       "change of the code or of the scenario's protocol)"},
  };
  return kExamples;
}

}  // namespace

std::string WrapHelp(const std::string& text, size_t width, size_t column) {
  std::string out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) WrapLine(line, width, column, &out);
  if (!text.empty() && text.back() != '\n' && !out.empty()) out.pop_back();
  return out;
}

std::shared_ptr<CLI::Formatter> WrappingFormatter() {
  auto f = std::make_shared<Wrapping>();
  f->column_width(kHelpColumn);
  return f;
}

size_t EditDistance(const std::string& a, const std::string& b) {
  // d[i][j]: the distance of a's first i and b's first j characters.
  std::vector<std::vector<size_t>> d(a.size() + 1, std::vector<size_t>(b.size() + 1));
  for (size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    for (size_t j = 1; j <= b.size(); ++j) {
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[a.size()][b.size()];
}

std::string Closest(const std::string& word, const std::vector<std::string>& candidates) {
  const size_t allowed = std::min<size_t>(3, std::max<size_t>(1, word.size() / 3));
  std::string best;
  size_t best_d = allowed + 1;
  for (const auto& c : candidates) {
    const size_t d = EditDistance(word, c);
    if (d < best_d) best = c, best_d = d;
  }
  return best;
}

void AddExamples(CLI::App& app) {
  const auto& examples = Examples();
  app.footer("Example:\n  " + examples.at(""));
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
    const auto it = examples.find(sub->get_name());
    if (it != examples.end()) sub->footer("Example:\n  " + it->second);
  }
}

std::string UnknownOptionHint(const CLI::App& sub, const std::vector<std::string>& args) {
  std::vector<std::string> names;
  for (const CLI::Option* o : sub.get_options())
    for (const auto& n : o->get_lnames()) names.push_back("--" + n);
  std::string hint;
  for (const auto& a : args) {
    if (a == "--") break;
    if (a.rfind("--", 0) != 0 || a.size() < 3) continue;
    const std::string name = a.substr(0, a.find('='));
    if (std::find(names.begin(), names.end(), name) != names.end()) continue;
    const std::string near = Closest(name, names);
    hint +=
        (hint.empty() ? "" : "; ") + ("unknown option " + name) + (near.empty() ? "" : " (did you mean " + near + "?)");
  }
  return hint;
}

std::vector<std::string> ShippedScenarios() {
  std::vector<std::string> names;
  const std::string dir = scenario::ScenarioDir();
  std::error_code ec;
  if (dir.empty() || !fs::is_directory(dir, ec)) return names;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().extension() == ".yaml") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

CLI::Validator ScenarioName() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        std::error_code ec;
        const bool bare =
            s.find('/') == std::string::npos && fs::path(s).extension() != ".yaml" && fs::path(s).extension() != ".yml";
        if (!bare || fs::exists(fs::symlink_status(s, ec))) return "";
        const std::vector<std::string> shipped = ShippedScenarios();
        if (shipped.empty() || std::find(shipped.begin(), shipped.end(), s) != shipped.end()) return "";
        std::string list;
        for (const auto& n : shipped) list += (list.empty() ? "" : ", ") + n;
        const std::string near = Closest(s, shipped);
        return "unknown scenario '" + s + "'" + (near.empty() ? "" : "; did you mean '" + near + "'?") + " (no file " +
               s + ", no " + (fs::path(scenario::ScenarioDir()) / (s + ".yaml")).string() + "; shipped: " + list +
               "; or give the path of a scenario YAML file)";
      },
      "");
}

}  // namespace bacsim::cli
