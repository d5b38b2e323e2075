#include "report_html.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <stdexcept>

#include "command.hpp"
#include "natmo/ir/read_file.hpp"
#include "output_file.hpp"

namespace natmo::detail {
// cli/CMakeLists.txt: report.js and report.css, bundled from report/web
// (none when natmo was built without node).
const std::map<std::string, std::string>& embedded_report();
}  // namespace natmo::detail

namespace natmo::cli {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

// What a column of trajectory.csv holds, from its header name: the new
// names ("q:JOINT [rad]", "term:NAME [J]", "error:GOAL [m]", "tip_x [m]")
// and an older natmo's ("q0", the terms' bare names after "mode").
enum class ColumnKind {
  kTime,
  kQ,
  kQd,
  kTau,
  kPotential,
  kKinetic,
  kEnergy,
  kMode,
  kTerm,
  kTip,
  kError,
  kUnknown
};

struct Column {
  ColumnKind kind = ColumnKind::kUnknown;
  std::string name;  // the joint, term or goal; tip: x, y or z
  std::string unit;  // from "[...]"; empty when the header has none
};

Column classify(const std::string& header, bool after_mode) {
  Column c;
  std::string name = header;
  if (const auto open = name.rfind(" [");
      open != std::string::npos && name.back() == ']') {
    c.unit = name.substr(open + 2, name.size() - open - 3);
    name.resize(open);
  }
  static const std::regex old_joint("(q|qd|tau)([0-9]+)");
  std::smatch m;
  const auto colon = name.find(':');
  const std::string prefix =
      colon == std::string::npos ? std::string() : name.substr(0, colon);
  const std::string rest =
      colon == std::string::npos ? name : name.substr(colon + 1);
  static const std::map<std::string, ColumnKind> prefixed = {
      {"q", ColumnKind::kQ},
      {"qd", ColumnKind::kQd},
      {"tau", ColumnKind::kTau},
      {"term", ColumnKind::kTerm},
      {"error", ColumnKind::kError}};
  static const std::map<std::string, ColumnKind> plain = {
      {"t", ColumnKind::kTime},          {"potential", ColumnKind::kPotential},
      {"kinetic", ColumnKind::kKinetic}, {"energy", ColumnKind::kEnergy},
      {"mode", ColumnKind::kMode},       {"tip_x", ColumnKind::kTip},
      {"tip_y", ColumnKind::kTip},       {"tip_z", ColumnKind::kTip}};
  if (auto it = prefixed.find(prefix); it != prefixed.end()) {
    c.kind = it->second;
    c.name = rest;
  } else if (auto p = plain.find(name); p != plain.end()) {
    c.kind = p->second;
    c.name = c.kind == ColumnKind::kTip ? name.substr(4) : name;
  } else if (std::regex_match(name, m, old_joint)) {
    c.kind = m[1] == "q"    ? ColumnKind::kQ
             : m[1] == "qd" ? ColumnKind::kQd
                            : ColumnKind::kTau;
    c.name = "joint" + m[2].str();
  } else if (after_mode) {
    c.kind = ColumnKind::kTerm;  // an older natmo's bare term names
    c.name = name;
  }
  return c;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    fields.push_back(line.substr(start, comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return fields;
}

// Six significant digits: what a plot or a replay can show, and a third of
// the size of the shortest round trip.
double rounded(double v) {
  if (!std::isfinite(v) || v == 0.0) return v;
  char buffer[32];
  const auto end = std::to_chars(buffer, buffer + sizeof buffer, v,
                                 std::chars_format::general, 6);
  double out = v;
  std::from_chars(buffer, end.ptr, out);
  return out;
}

Json number(const std::string& field) {
  double v = 0.0;
  const auto [ptr, ec] =
      std::from_chars(field.data(), field.data() + field.size(), v);
  if (ec != std::errc() || ptr != field.data() + field.size() ||
      !std::isfinite(v))
    return Json();  // null: a gap in the plot
  return rounded(v);
}

// Joint names: scene.json's, else the CSV's, else summary.json's limits.
std::vector<std::string> joint_names(const std::vector<Column>& columns,
                                     const Json& scene, const Json& summary) {
  std::vector<std::string> names;
  if (scene.is_object() && scene.contains("robot")) {
    for (const Json& j : scene["robot"]["joints"]) names.push_back(j["name"]);
    return names;
  }
  for (const Column& c : columns)
    if (c.kind == ColumnKind::kQ) names.push_back(c.name);
  if (!summary.is_object() || !summary.contains("limits")) return names;
  for (const auto& [kind, peaks] : summary["limits"].items()) {
    if (!peaks.is_object() || !peaks.contains("joints")) continue;
    const Json& joints = peaks["joints"];
    if (joints.size() != names.size()) break;
    for (std::size_t i = 0; i < names.size(); ++i)
      names[i] = joints[i].value("joint", names[i]);
    break;
  }
  return names;
}

Json read_json_file(const fs::path& path) {
  std::string text, error;
  if (!read_regular_file(path.string(), &text, &error)) {
    throw UsageError(fmt::format("cannot open '{}': {}", path.string(), error));
  }
  try {
    return Json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw UsageError(fmt::format(
        "'{}' is not valid JSON ({}); run the task again to write it",
        path.string(), e.what()));
  }
}

}  // namespace

bool report_built_in() {
  return detail::embedded_report().count("report.js") > 0;
}

std::string report_missing_message() {
  return "this natmo was built without the HTML report (node and npm were "
         "missing or `npm ci` failed when it was configured); install "
         "nodejs and npm (scripts/bootstrap.sh) and build natmo again";
}

void require_report(std::string_view option) {
  if (report_built_in()) return;
  throw OutputError(
      option.empty() ? report_missing_message()
                     : fmt::format("{}: {}", option, report_missing_message()));
}

Json run_report_data(const std::string& title, std::istream& csv,
                     const Json& summary, const Json& scene,
                     std::vector<std::string> notes) {
  std::string line;
  if (!std::getline(csv, line) || line.empty()) {
    throw UsageError("trajectory.csv has no header line");
  }
  const std::vector<std::string> header = split(line);
  std::vector<Column> columns;
  bool after_mode = false;
  for (const std::string& h : header) {
    columns.push_back(classify(h, after_mode));
    after_mode = after_mode || columns.back().kind == ColumnKind::kMode;
  }
  // Rows: whole lines with every field (a killed run may leave half a
  // line at the end).
  const std::streampos body = csv.tellg();
  long rows = 0;
  while (std::getline(csv, line)) {
    if (!csv.eof() && std::count(line.begin(), line.end(), ',') + 1 ==
                          static_cast<long>(header.size()))
      ++rows;
  }
  csv.clear();
  csv.seekg(body);
  const long stride = std::max(1L, (rows + kReportFrames - 1) / kReportFrames);

  std::vector<Json> values(columns.size(), Json::array());
  std::vector<std::string> mode_names;
  Json modes = Json::array();
  long row = 0;
  long skipped = 0;
  while (std::getline(csv, line)) {
    std::vector<std::string> fields = split(line);
    if (csv.eof() || fields.size() != header.size()) {
      ++skipped;
      continue;
    }
    const bool last = row == rows - 1;
    if (row++ % stride != 0 && !last) continue;
    for (std::size_t c = 0; c < columns.size(); ++c) {
      if (columns[c].kind != ColumnKind::kMode) {
        values[c].push_back(number(fields[c]));
        continue;
      }
      auto it = std::find(mode_names.begin(), mode_names.end(), fields[c]);
      if (it == mode_names.end()) {
        mode_names.push_back(fields[c]);
        it = mode_names.end() - 1;
      }
      modes.push_back(it - mode_names.begin());
    }
  }
  if (skipped > 0) {
    notes.push_back(fmt::format(
        "trajectory.csv: {} line{} without all {} fields left out (the end of "
        "an interrupted run?)",
        skipped, skipped == 1 ? "" : "s", header.size()));
  }

  Json tr;
  tr["rows_logged"] = rows;
  tr["stride"] = stride;
  tr["t"] = Json::array();
  tr["joint_names"] = joint_names(columns, scene, summary);
  tr["q"] = Json::array();
  tr["qd"] = Json::array();
  tr["tau"] = Json::array();
  tr["terms"] = Json::array();
  tr["errors"] = Json::array();
  Json tip = Json::array();
  for (std::size_t c = 0; c < columns.size(); ++c) {
    const Column& col = columns[c];
    switch (col.kind) {
      case ColumnKind::kTime:
        tr["t"] = std::move(values[c]);
        break;
      case ColumnKind::kQ:
        tr["q"].push_back(std::move(values[c]));
        break;
      case ColumnKind::kQd:
        tr["qd"].push_back(std::move(values[c]));
        break;
      case ColumnKind::kTau:
        tr["tau"].push_back(std::move(values[c]));
        break;
      case ColumnKind::kPotential:
      case ColumnKind::kKinetic:
      case ColumnKind::kEnergy:
        tr[col.name] = std::move(values[c]);
        break;
      case ColumnKind::kTerm:
        tr["terms"].push_back(
            {{"name", col.name}, {"values", std::move(values[c])}});
        break;
      case ColumnKind::kTip:
        tip.push_back(std::move(values[c]));
        break;
      case ColumnKind::kError:
        tr["errors"].push_back({{"name", col.name},
                                {"unit", col.unit},
                                {"values", std::move(values[c])}});
        break;
      case ColumnKind::kMode:
      case ColumnKind::kUnknown:
        break;
    }
  }
  tr["tip"] = tip.size() == 3 ? tip : Json();
  if (mode_names.empty()) {
    mode_names.push_back("");
    modes = Json::array();
    for (std::size_t k = 0; k < tr["t"].size(); ++k) modes.push_back(0);
  }
  tr["mode_names"] = mode_names;
  tr["mode"] = std::move(modes);
  if (tr["t"].empty() && rows > 0) {
    throw UsageError("trajectory.csv has no time column 't [s]'");
  }

  Json data;
  data["kind"] = "run";
  data["title"] = title;
  data["summary"] = summary;
  data["scene"] = scene;
  data["notes"] = notes;
  data["trajectory"] = std::move(tr);
  return data;
}

Json run_folder_report_data(const fs::path& folder) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    throw UsageError(fmt::format(
        "'{}' is not a run folder; give the folder of natmo run --out",
        folder.string()));
  }
  const fs::path csv_path = folder / "trajectory.csv";
  if (!fs::is_regular_file(csv_path, ec)) {
    throw UsageError(fmt::format(
        "'{}' has no trajectory.csv; give the folder of natmo run --out",
        folder.string()));
  }
  std::vector<std::string> notes;
  Json summary, scene;
  if (fs::is_regular_file(folder / "summary.json", ec)) {
    summary = read_json_file(folder / "summary.json");
  } else {
    notes.push_back(
        "No summary.json: the run did not finish (killed?); no status or "
        "events.");
  }
  if (fs::is_regular_file(folder / "scene.json", ec)) {
    scene = read_json_file(folder / "scene.json");
  } else {
    notes.push_back(
        "No scene.json (a run of an older natmo): no 3D replay; run the task "
        "again for one.");
  }
  std::ifstream csv(csv_path, std::ios::binary);
  if (!csv) {
    throw UsageError(fmt::format("cannot open '{}'", csv_path.string()));
  }
  std::string title = "natmo run";
  if (summary.is_object() && summary.contains("task")) {
    title = fmt::format("natmo run: {} ({})", summary.value("task", ""),
                        summary.value("file", ""));
  }
  return run_report_data(title, csv, summary, scene, std::move(notes));
}

std::size_t write_run_report(const fs::path& folder, const fs::path& file) {
  const std::string page = report_page(run_folder_report_data(folder));
  write_output_file(file, page);
  return page.size();
}

std::string report_page(const Json& data) {
  if (!report_built_in()) throw std::logic_error(report_missing_message());
  const auto& files = detail::embedded_report();
  // "</" never ends the data's script element early: "<\/" in JSON text.
  std::string json = data.dump(-1, ' ', false, Json::error_handler_t::replace);
  std::string escaped;
  escaped.reserve(json.size());
  for (std::size_t i = 0; i < json.size(); ++i) {
    if (json[i] == '<' && i + 1 < json.size() && json[i + 1] == '/') {
      escaped += "<\\/";
      ++i;
    } else {
      escaped += json[i];
    }
  }
  std::string title = data.value("title", std::string("natmo report"));
  std::string safe_title;
  for (char ch : title) {
    if (ch == '<')
      safe_title += "&lt;";
    else if (ch == '&')
      safe_title += "&amp;";
    else
      safe_title += ch;
  }
  std::string page;
  page.reserve(escaped.size() + files.at("report.js").size() + 4096);
  page +=
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  page += "<meta name=\"generator\" content=\"natmo\">\n<title>" + safe_title +
          "</title>\n<style>\n";
  page += files.at("report.css");
  page += "\n</style>\n</head>\n<body>\n<div id=\"app\"></div>\n";
  page += "<script type=\"application/json\" id=\"natmo-data\">";
  page += escaped;
  page += "</script>\n<script>\n";
  // The bundle is inlined as it is: it must not end its element itself.
  if (files.at("report.js").find("</script") != std::string::npos)
    throw std::logic_error("the embedded report.js contains \"</script\"");
  page += files.at("report.js");
  page += "\n</script>\n</body>\n</html>\n";
  return page;
}

}  // namespace natmo::cli
