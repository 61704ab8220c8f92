// docs/thesis.md held to the scenario files: every row of its tables
//   | Quantity | Thesis value | Scenario | Key | Value in file | Status |
// names a key of a scenario file that holds the row's value, an `as printed`
// row's thesis value is that value, and every scenarios/thesis_*.yaml file is
// in some row. A self-test on an inline table shows the check fails on a
// wrong row.
//
// Key: a path into the YAML, steps separated by '.', each a map key with
// optional selections in brackets: [3] the item at that index, [*] every
// item, [word] the item whose `id` or `name` is word (exactly one). Several
// paths separated by commas must all hold the value. Backticks are ignored.
//
// Value in file: compared as doubles (relative 1e-12) when both it and the
// file's scalar are numbers, else as text.
//
// Thesis value of an `as printed` row (thesis_number below): an optional
// sign (-, +, U+2212 minus), digits with an optional fraction, an optional
// exponent, then optionally a space and a unit. The exponent is e/E and an
// integer (1e-6), or × (or x) 10 and a power written ^{-3}, ^-3 or in
// superscript digits ⁻³; a bare 10 with such a power is the power itself
// (10^{-5}, 10⁻⁵). The unit is any text without an ASCII digit and is not
// interpreted: "0.001 s" reads 0.001 and "0.1 ms" reads 0.1, so a value
// whose unit differs from the file's is `converted:`, not `as printed`.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace teleop::test {
namespace {

constexpr std::string_view kHeader =
    "| Quantity | Thesis value | Scenario | Key | Value in file | Status |";
constexpr std::string_view kNone = "—";

enum Column { kQuantity, kThesis, kScenario, kKey, kValue, kStatus, kColumns };

struct Row {
  int line = 0;
  std::array<std::string, kColumns> cells;
};

std::string trimmed(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return "";
  const auto last = s.find_last_not_of(" \t\r");
  return std::string(s.substr(first, last - first + 1));
}

/// A cell's text without backticks and surrounding blanks.
std::string plain(std::string_view cell) {
  std::string out;
  for (char c : cell) {
    if (c != '`') out += c;
  }
  return trimmed(out);
}

/// The cells of a table line "| a | b |" (a "\|" is a literal bar).
std::vector<std::string> cells_of(std::string_view line) {
  std::vector<std::string> cells;
  std::string cell;
  for (std::size_t i = 1; i < line.size(); ++i) {
    if (line[i] == '\\' && i + 1 < line.size() && line[i + 1] == '|') {
      cell += '|';
      ++i;
    } else if (line[i] == '|') {
      cells.push_back(plain(cell));
      cell.clear();
    } else {
      cell += line[i];
    }
  }
  return cells;
}

/// The rows under every kHeader of `markdown`; a malformed row goes to
/// `problems` as "<source>:<line>: ...".
std::vector<Row> parse_tables(const std::string& markdown, const std::string& source,
                              std::vector<std::string>& problems) {
  std::vector<Row> rows;
  std::istringstream in(markdown);
  std::string line;
  int number = 0;
  enum { kOutside, kSeparator, kBody } state = kOutside;
  while (std::getline(in, line)) {
    ++number;
    const std::string text = trimmed(line);
    if (state == kOutside) {
      if (text == kHeader) state = kSeparator;
      continue;
    }
    const std::string where = source + ":" + std::to_string(number) + ": ";
    if (state == kSeparator) {
      if (text.find_first_not_of("|-: ") != std::string::npos) {
        problems.push_back(where + "expected the separator line under the header");
      }
      state = kBody;
      continue;
    }
    if (text.empty() || text.front() != '|') {
      state = kOutside;
      continue;
    }
    const auto cells = cells_of(text);
    if (cells.size() != kColumns || text.back() != '|') {
      problems.push_back(where + "expected 6 cells, got " + std::to_string(cells.size()));
      continue;
    }
    Row row{number, {}};
    std::copy(cells.begin(), cells.end(), row.cells.begin());
    rows.push_back(std::move(row));
  }
  return rows;
}

// ------------------------------------------------------------ numbers

/// Reads `s` from the front of the cursor `c` when it is there.
bool eat(std::string_view& c, std::string_view s) {
  if (!c.starts_with(s)) return false;
  c.remove_prefix(s.size());
  return true;
}

void skip_blanks(std::string_view& c) {
  while (eat(c, " ") || eat(c, "\u00a0")) {
  }
}

std::string ascii_digits(std::string_view& c) {
  std::string out;
  while (!c.empty() && c.front() >= '0' && c.front() <= '9') {
    out += c.front();
    c.remove_prefix(1);
  }
  return out;
}

/// "-", "+" or "" for an optional sign (U+2212 reads as "-").
std::string sign_of(std::string_view& c) {
  if (eat(c, "-") || eat(c, "\u2212")) return "-";
  eat(c, "+");
  return "";
}

/// A signed integer in superscript digits, or nullopt.
std::optional<std::string> superscript_int(std::string_view& c) {
  static const std::array<std::string_view, 10> kDigits = {"\u2070", "\u00b9", "\u00b2", "\u00b3",
                                                           "\u2074", "\u2075", "\u2076", "\u2077",
                                                           "\u2078", "\u2079"};
  std::string out = eat(c, "\u207b") ? "-" : "";
  if (out.empty()) eat(c, "\u207a");
  const std::size_t signs = out.size();
  for (bool more = true; more;) {
    more = false;
    for (std::size_t d = 0; d < kDigits.size() && !more; ++d) {
      if (eat(c, kDigits[d])) {
        out += static_cast<char>('0' + d);
        more = true;
      }
    }
  }
  if (out.size() == signs) return std::nullopt;
  return out;
}

/// The power of ten after "10": ^{-3}, ^-3 or ⁻³; nullopt when absent.
std::optional<std::string> power_of_ten(std::string_view& c) {
  if (!eat(c, "^")) return superscript_int(c);
  const bool braced = eat(c, "{");
  std::string power = sign_of(c);
  const std::string digits = ascii_digits(c);
  if (digits.empty() || (braced && !eat(c, "}"))) return std::nullopt;
  return power + digits;
}

/// The exponent after a mantissa: e-6, or × 10 and a power. "" when there
/// is none (the cursor unmoved), nullopt when it is malformed.
std::optional<std::string> exponent_of(std::string_view& c) {
  std::string_view probe = c;
  if (eat(probe, "e") || eat(probe, "E")) {
    std::string power = sign_of(probe);
    const std::string digits = ascii_digits(probe);
    if (digits.empty()) return std::nullopt;
    c = probe;
    return power + digits;
  }
  skip_blanks(probe);
  if (!eat(probe, "\u00d7") && !eat(probe, "x")) return "";
  skip_blanks(probe);
  if (!eat(probe, "10")) return "";  // an "x" starting the unit
  auto power = power_of_ten(probe);
  if (power) c = probe;
  return power;
}

/// The number of a thesis value cell (the forms at the top of this file).
std::optional<double> thesis_number(std::string_view cell) {
  std::string_view c = cell;
  skip_blanks(c);
  const std::string sign = sign_of(c);
  std::string mantissa = ascii_digits(c);
  if (mantissa.empty()) return std::nullopt;
  if (eat(c, ".")) {
    const std::string fraction = ascii_digits(c);
    if (fraction.empty()) return std::nullopt;
    mantissa += "." + fraction;
  }
  std::optional<std::string> power = exponent_of(c);
  if (power && power->empty() && mantissa == "10") {
    std::string_view probe = c;
    if (auto bare = power_of_ten(probe)) {
      c = probe;
      mantissa = "1";
      power = bare;
    }
  }
  if (!power) return std::nullopt;
  const std::string unit = trimmed(c);
  if (!unit.empty() &&
      (c.front() != ' ' || unit.find_first_of("0123456789") != std::string::npos)) {
    return std::nullopt;
  }
  const std::string text = sign + mantissa + (power->empty() ? "" : "e" + *power);
  return std::strtod(text.c_str(), nullptr);
}

/// `text` as a double when all of it is one.
std::optional<double> as_double(const std::string& text) {
  if (text.empty()) return std::nullopt;
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || !std::isfinite(value)) return std::nullopt;
  return value;
}

bool same_number(double a, double b) {
  return a == b || std::abs(a - b) <= 1e-12 * std::max(std::abs(a), std::abs(b));
}

/// Numbers compared as doubles, anything else as text.
bool same_value(const std::string& a, const std::string& b) {
  const auto x = as_double(a);
  const auto y = as_double(b);
  if (x && y) return same_number(*x, *y);
  return a == b;
}

// ------------------------------------------------------------ key paths

/// The steps of a path: "a[b].c" -> "a", "[b]", "c" (a '.' inside brackets
/// does not split).
std::vector<std::string> steps_of(std::string_view path) {
  std::vector<std::string> steps;
  std::string step;
  bool bracket = false;
  for (char ch : path) {
    if (!bracket && (ch == '.' || ch == '[')) {
      if (!step.empty()) steps.push_back(step);
      step = ch == '[' ? "[" : "";
      bracket = ch == '[';
    } else {
      step += ch;
      if (ch == ']') {
        steps.push_back(step);
        step.clear();
        bracket = false;
      }
    }
  }
  if (!step.empty()) steps.push_back(step);
  return steps;
}

/// The items of `list` that `selector` ("*", an index, or an id/name) picks.
std::vector<YAML::Node> select(const YAML::Node& list, const std::string& selector) {
  std::vector<YAML::Node> out;
  const bool index =
      !selector.empty() && selector.find_first_not_of("0123456789") == std::string::npos;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const YAML::Node item = list[i];
    bool match = selector == "*" || (index && std::to_string(i) == selector);
    for (const char* field : {"id", "name"}) {
      if (!index && item.IsMap() && item[field] && item[field].IsScalar() &&
          item[field].Scalar() == selector) {
        match = true;
      }
    }
    if (match) out.push_back(item);
  }
  return out;
}

/// The nodes one step below `node`, or an error text.
std::vector<YAML::Node> step_into(const YAML::Node& node, const std::string& step,
                                  std::string& error) {
  if (step.front() != '[') {
    if (node.IsMap() && node[step]) return {node[step]};
    error = "no key '" + step + "'";
    return {};
  }
  const std::string selector = step.size() > 2 ? step.substr(1, step.size() - 2) : "";
  if (!node.IsSequence() || step.back() != ']') {
    error = "not a list to select " + step + " from";
    return {};
  }
  auto items = select(node, selector);
  const bool named =
      selector != "*" && selector.find_first_not_of("0123456789") != std::string::npos;
  if (items.empty() || (named && items.size() > 1)) {
    error = (items.empty() ? "no item " : "more than one item ") + step;
    items.clear();
  }
  return items;
}

/// The nodes at `path` in `root` (several for [*]); empty with `error` set
/// when a step is missing.
std::vector<YAML::Node> resolve(const YAML::Node& root, std::string_view path, std::string& error) {
  std::vector<YAML::Node> nodes{root};
  std::string walked;
  for (const std::string& step : steps_of(path)) {
    std::vector<YAML::Node> next;
    for (const YAML::Node& node : nodes) {
      for (YAML::Node& child : step_into(node, step, error)) next.push_back(child);
      if (!error.empty()) {
        error += " at '" + (walked.empty() ? std::string("(top)") : walked) + "'";
        return {};
      }
    }
    nodes = std::move(next);  // moves the vector: no YAML::Node is assigned
    walked += (walked.empty() || step.front() == '[' ? "" : ".") + step;
  }
  if (nodes.empty()) error = "empty path";
  return nodes;
}

std::vector<std::string> split_keys(const std::string& cell) {
  std::vector<std::string> keys;
  std::istringstream in(cell);
  for (std::string key; std::getline(in, key, ',');) {
    if (!trimmed(key).empty()) keys.push_back(trimmed(key));
  }
  return keys;
}

// ------------------------------------------------------------ the check

/// A scenario's YAML by file name, or nullptr with `error` set.
using Loader = std::function<const YAML::Node*(const std::string& file, std::string& error)>;

/// Problems of the Status cell alone ("" when none).
std::string status_problem(const Row& row) {
  const std::string& status = row.cells[kStatus];
  const bool unused = status.starts_with("not used:");
  const bool used = status == "as printed" || status.starts_with("as printed ") ||
                    status.starts_with("converted:") || status.starts_with("replaced: because");
  if (!used && !unused) {
    return "Status must start with 'as printed', 'converted:', 'replaced: because' or 'not used:'";
  }
  const bool none =
      row.cells[kScenario] == kNone && row.cells[kKey] == kNone && row.cells[kValue] == kNone;
  if (unused && !none) return "a 'not used:' row has — for Scenario, Key and Value in file";
  const bool some = row.cells[kScenario] != kNone && row.cells[kKey] != kNone &&
                    row.cells[kValue] != kNone && !row.cells[kValue].empty();
  if (used && !some) return "a used value needs a Scenario, a Key and a Value in file";
  return "";
}

/// Problems of one key path of `row` in `root`.
void check_key(const Row& row, const YAML::Node& root, const std::string& key,
               std::vector<std::string>& problems) {
  std::string error;
  const auto nodes = resolve(root, key, error);
  if (!error.empty()) problems.push_back(key + ": " + error);
  for (const YAML::Node& node : nodes) {
    if (!node.IsScalar()) {
      problems.push_back(key + ": not a single value");
    } else if (!same_value(node.Scalar(), row.cells[kValue])) {
      problems.push_back(key + " is " + node.Scalar() + " in the file, not " + row.cells[kValue]);
    }
  }
}

/// The problems of one row (empty when it holds).
std::vector<std::string> row_problems(const Row& row, const Loader& load) {
  if (const std::string problem = status_problem(row); !problem.empty()) return {problem};
  if (row.cells[kScenario] == kNone) return {};
  std::string error;
  const YAML::Node* root = load(row.cells[kScenario], error);
  if (root == nullptr) return {row.cells[kScenario] + ": " + error};
  std::vector<std::string> problems;
  const auto keys = split_keys(row.cells[kKey]);
  for (const std::string& key : keys) check_key(row, *root, key, problems);
  if (row.cells[kStatus].starts_with("as printed")) {
    const auto thesis = thesis_number(row.cells[kThesis]);
    const auto value = as_double(row.cells[kValue]);
    if (!thesis && row.cells[kThesis] != row.cells[kValue]) {
      problems.push_back("thesis value '" + row.cells[kThesis] +
                         "' is not a number this test reads");
    } else if (thesis && (!value || !same_number(*thesis, *value))) {
      problems.push_back("as printed, but the thesis value " + row.cells[kThesis] +
                         " is not the value in file " + row.cells[kValue]);
    }
  }
  return problems;
}

/// Every problem of `rows`, each naming its row "<source>:<line> (Quantity |
/// Scenario | Key): ...".
std::vector<std::string> check_rows(const std::vector<Row>& rows, const std::string& source,
                                    const Loader& load) {
  std::vector<std::string> out;
  for (const Row& row : rows) {
    const std::string name = source + ":" + std::to_string(row.line) + " (" + row.cells[kQuantity] +
                             " | " + row.cells[kScenario] + " | " + row.cells[kKey] + "): ";
    for (const std::string& problem : row_problems(row, load)) out.push_back(name + problem);
  }
  return out;
}

// ------------------------------------------------------------ the files

const std::filesystem::path kSource(TELEOP_SOURCE_DIR);

std::string file_text(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

/// Loads scenarios/<file> once per file.
Loader scenario_loader() {
  auto cache = std::make_shared<std::map<std::string, YAML::Node>>();
  return [cache](const std::string& file, std::string& error) -> const YAML::Node* {
    if (auto it = cache->find(file); it != cache->end()) return &it->second;
    const auto path = kSource / "scenarios" / file;
    if (file.find('/') != std::string::npos || !std::filesystem::is_regular_file(path)) {
      error = "no such file in scenarios/";
      return nullptr;
    }
    try {
      return &cache->emplace(file, YAML::LoadFile(path.string())).first->second;
    } catch (const YAML::Exception& e) {
      error = e.what();
      return nullptr;
    }
  };
}

std::vector<Row> doc_rows() {
  const auto path = kSource / "docs" / "thesis.md";
  std::vector<std::string> problems;
  auto rows = parse_tables(file_text(path), "docs/thesis.md", problems);
  for (const auto& problem : problems) ADD_FAILURE() << problem;
  EXPECT_FALSE(rows.empty()) << path << " has no table under the header " << kHeader;
  return rows;
}

std::string joined(const std::vector<std::string>& lines) {
  std::string out;
  for (const auto& line : lines) out += line + "\n";
  return out;
}

TEST(ThesisTable, EveryRowHoldsToItsScenarioFile) {
  const auto rows = doc_rows();
  const auto problems = check_rows(rows, "docs/thesis.md", scenario_loader());
  EXPECT_TRUE(problems.empty()) << joined(problems);
}

TEST(ThesisTable, EveryThesisScenarioIsInSomeRow) {
  std::set<std::string> named;
  for (const Row& row : doc_rows()) named.insert(row.cells[kScenario]);
  std::vector<std::string> files;
  for (const auto& entry : std::filesystem::directory_iterator(kSource / "scenarios")) {
    const std::string name = entry.path().filename().string();
    if (name.starts_with("thesis_") && name.ends_with(".yaml")) files.push_back(name);
  }
  ASSERT_FALSE(files.empty());
  for (const std::string& file : files) {
    EXPECT_TRUE(named.contains(file)) << "scenarios/" << file << " is in no row of docs/thesis.md";
  }
}

// ------------------------------------------------------------ self-test

TEST(ThesisTable, ReadsTheThesisNumberForms) {
  const std::vector<std::pair<std::string, double>> good = {
      {"100", 100.0},        {"0.04", 0.04},          {"-1", -1.0},
      {"\u22121", -1.0},     {"1e-6", 1e-6},          {"0.000001", 1e-6},
      {"10^{-5}", 1e-5},     {"10^-5", 1e-5},         {"10⁻⁵", 1e-5},
      {"0.001 s", 0.001},    {"0.1 ms", 0.1},         {"16.9 × 10⁻³ kgm²", 16.9e-3},
      {"11×10^{-3}", 11e-3}, {"11 x 10^{-3}", 11e-3}, {"500 rad/s", 500.0},
      {"0.1555 N/m", 0.1555}};
  for (const auto& [cell, value] : good) {
    const auto read = thesis_number(cell);
    ASSERT_TRUE(read.has_value()) << cell;
    EXPECT_TRUE(same_number(*read, value)) << cell << " read as " << *read;
  }
  for (const std::string cell :
       {"", "P = 15", "Upper limit: 1", "1.5 2", "10^{-", "10⁻", "1.", "x"}) {
    EXPECT_FALSE(thesis_number(cell).has_value()) << cell;
  }
}

TEST(ThesisTable, ResolvesKeyPaths) {
  const YAML::Node root = YAML::Load(
      "period_s: 0.001\n"
      "manipulators:\n  - {id: a, mass_kg: 1.0}\n  - {id: b, mass_kg: 2.0}\n"
      "functions:\n  - name: f\n    controller: {type: smc, C: 30.0}\n");
  std::string error;
  EXPECT_EQ(resolve(root, "manipulators[b].mass_kg", error).at(0).Scalar(), "2.0");
  EXPECT_EQ(resolve(root, "manipulators[0].mass_kg", error).at(0).Scalar(), "1.0");
  EXPECT_EQ(resolve(root, "manipulators[*].mass_kg", error).size(), 2u);
  EXPECT_EQ(resolve(root, "functions[f].controller.type", error).at(0).Scalar(), "smc");
  EXPECT_TRUE(error.empty()) << error;
  EXPECT_TRUE(resolve(root, "functions[g].controller.C", error).empty());
  EXPECT_EQ(error, "no item [g] at 'functions'");
}

// A table with one good row of each kind and a wrong row of each kind; the
// check names exactly the wrong ones, by line.
const std::string kInlineTable = R"(# test
| Quantity | Thesis value | Scenario | Key | Value in file | Status |
| --- | --- | --- | --- | --- | --- |
| Ts | 0.001 s | `a.yaml` | `period_s` | 0.001 | as printed |
| C | 30 | a.yaml | functions[f].controller.C, functions[g].controller.C | 30.0 | as printed |
| M | 16.9 × 10⁻³ kgm² | a.yaml | manipulators[*].mass_kg | 0.644 | converted: J / r² |
| Type | smc | a.yaml | functions[f].controller.type | smc | as printed |
| Ku | 10^{-5} | — | — | — | not used: not modelled |
| wrong value | 0.001 s | a.yaml | period_s | 0.002 | as printed |
| wrong thesis value | 15 | a.yaml | functions[f].controller.C | 30.0 | as printed |
| missing key | 1 | a.yaml | functions[f].controller.Kf | 1 | as printed |
| missing item | 1 | a.yaml | manipulators[c].mass_kg | 0.644 | converted: x |
| one of [*] wrong | 1 | a.yaml | manipulators[*].force_constant_N_per_A | 2.92 | converted: x |
| missing file | 1 | b.yaml | period_s | 0.001 | converted: x |
| bad status | 1 | a.yaml | period_s | 0.001 | replaced: 0.001 |
| unused with key | 1 | a.yaml | period_s | 0.001 | not used: x |
| five cells | 1 | a.yaml | period_s | 0.001 |
)";

const char* const kInlineYaml = R"(period_s: 0.001
manipulators:
  - {id: m, mass_kg: 0.644, force_constant_N_per_A: 2.92}
  - {id: s, mass_kg: 0.644, force_constant_N_per_A: 3.0}
functions:
  - {name: f, controller: {type: smc, C: 30.0}}
  - {name: g, controller: {type: smc, C: 30}}
)";

TEST(ThesisTable, SelfTestNamesEveryWrongRow) {
  std::vector<std::string> parse_problems;
  const auto rows = parse_tables(kInlineTable, "t.md", parse_problems);
  ASSERT_EQ(parse_problems.size(), 1u);
  EXPECT_EQ(parse_problems[0], "t.md:17: expected 6 cells, got 5");
  ASSERT_EQ(rows.size(), 13u);

  const YAML::Node root = YAML::Load(kInlineYaml);
  const Loader load = [&root](const std::string& file, std::string& error) -> const YAML::Node* {
    if (file == "a.yaml") return &root;
    error = "no such file";
    return nullptr;
  };
  const auto problems = check_rows(rows, "t.md", load);
  std::set<std::string> lines;  // the rows named (a row may have several problems)
  for (const auto& problem : problems) lines.insert(problem.substr(0, problem.find(' ')));
  const std::set<std::string> expected = {"t.md:9",  "t.md:10", "t.md:11", "t.md:12",
                                          "t.md:13", "t.md:14", "t.md:15", "t.md:16"};
  EXPECT_EQ(lines, expected) << joined(problems);
  ASSERT_FALSE(problems.empty());
  EXPECT_EQ(problems[0],
            "t.md:9 (wrong value | a.yaml | period_s): period_s is 0.001 in the file, not 0.002");
}

}  // namespace
}  // namespace teleop::test
