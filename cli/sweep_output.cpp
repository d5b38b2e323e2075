// natmo sweep's files and table: see sweep_output.hpp.
#include "sweep_output.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <sstream>

#include "command.hpp"
#include "json_output.hpp"
#include "text_table.hpp"

namespace natmo::cli {
namespace {

using Json = nlohmann::ordered_json;

// The shortest text that reads back as the same double.
std::string exact(double value) { return fmt::format("{}", value); }

std::string vector_text(const Eigen::VectorXd& v, const char* separator) {
  std::string text;
  for (Eigen::Index i = 0; i < v.size(); ++i)
    text += (i ? separator : "") + exact(v[i]);
  return text;
}

Json vector_json(const Eigen::VectorXd& v) {
  Json a = Json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

Eigen::VectorXd json_vector(const nlohmann::json& j) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(j.size()));
  for (std::size_t i = 0; i < j.size(); ++i)
    v[static_cast<Eigen::Index>(i)] = j[i].get<double>();
  return v;
}

Json interval_json(const Interval& i) {
  return Json::array({i.lower, i.upper});
}

std::string percent(double fraction) {
  return fmt::format("{:.1f}", 100.0 * fraction);
}

std::vector<std::string> split(const std::string& line, char separator) {
  std::vector<std::string> cells;
  std::string cell;
  for (const char c : line) {
    if (c == separator) {
      cells.push_back(cell);
      cell.clear();
    } else {
      cell += c;
    }
  }
  cells.push_back(cell);
  return cells;
}

// ---- SVG plots ----

const char* const kColours[] = {
    "#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#e6ab02", "#a6761d",
    "#666666", "#1f78b4", "#b2df8a", "#fb9a99", "#cab2d6", "#000000"};

const char* outcome_colour(SweepOutcome o) {
  return kColours[static_cast<std::size_t>(o) % std::size(kColours)];
}

struct Frame {
  double x0, x1, y0, y1;  // data ranges
  double width = 420, height = 300, margin = 45;
  double px(double x) const {
    return margin + (x - x0) / std::max(x1 - x0, 1e-12) * (width - 2 * margin);
  }
  double py(double y) const {
    return height - margin -
           (y - y0) / std::max(y1 - y0, 1e-12) * (height - 2 * margin);
  }
};

std::string svg_axes(const Frame& f, const std::string& x_label,
                     const std::string& y_label) {
  std::string s = fmt::format(
      "<svg xmlns='http://www.w3.org/2000/svg' width='{}' height='{}' font-size='11'>"
      "<rect x='{}' y='{}' width='{}' height='{}' fill='none' stroke='#888'/>",
      f.width, f.height, f.margin, f.margin, f.width - 2 * f.margin,
      f.height - 2 * f.margin);
  for (int k = 0; k <= 4; ++k) {
    const double x = f.x0 + (f.x1 - f.x0) * k / 4.0;
    const double y = f.y0 + (f.y1 - f.y0) * k / 4.0;
    s += fmt::format(
        "<text x='{:.1f}' y='{:.1f}' text-anchor='middle'>{:.3g}</text>",
        f.px(x), f.height - f.margin + 14, x);
    s += fmt::format(
        "<text x='{:.1f}' y='{:.1f}' text-anchor='end'>{:.3g}</text>",
        f.margin - 4, f.py(y) + 4, y);
  }
  s += fmt::format("<text x='{:.1f}' y='{:.1f}' text-anchor='middle'>{}</text>",
                   f.width / 2, f.height - 8, x_label);
  s += fmt::format(
      "<text x='12' y='{:.1f}' transform='rotate(-90 12 {:.1f})' text-anchor='middle'>{}</text>",
      f.height / 2, f.height / 2, y_label);
  return s;
}

std::string legend(const std::vector<SweepOutcome>& outcomes) {
  std::string s = "<p>";
  for (const SweepOutcome o : outcomes)
    s += fmt::format("<span style='color:{}'>&#9679;</span> {} &nbsp; ",
                     outcome_colour(o), to_string(o));
  return s + "</p>";
}

// Fraction of each outcome against the cells, with the intervals as bars.
std::string fraction_plot(const SweepConfig& config,
                          const std::vector<CellSummary>& cells,
                          const std::vector<SweepOutcome>& outcomes) {
  // One numeric axis of scalar values: plotted against its values.
  const bool numeric =
      config.axes.size() == 1 &&
      std::all_of(config.axes[0].values.begin(), config.axes[0].values.end(),
                  [](const auto& v) { return v.size() == 1; });
  auto x_of = [&](std::size_t c) {
    return numeric
               ? config.axes[0]
                     .values[static_cast<std::size_t>(config.cells[c][0])][0]
               : static_cast<double>(c);
  };
  double x0 = x_of(0), x1 = x_of(0);
  for (std::size_t c = 0; c < cells.size(); ++c) {
    x0 = std::min(x0, x_of(c));
    x1 = std::max(x1, x_of(c));
  }
  if (x1 == x0) {
    x0 -= 1;
    x1 += 1;
  }
  Frame f{x0, x1, 0.0, 1.0};
  f.width = 560;
  std::string s = svg_axes(
      f, numeric ? config.axes[0].name : "cell (see the table)", "fraction");
  for (const SweepOutcome o : outcomes) {
    std::string points;
    for (std::size_t c = 0; c < cells.size(); ++c) {
      double p = 0.0;
      Interval w = wilson_interval(0, cells[c].samples);
      for (const OutcomeShare& sh : cells[c].shares)
        if (sh.outcome == o) {
          p = sh.fraction;
          w = sh.interval;
        }
      const double x = f.px(x_of(c));
      points += fmt::format("{:.1f},{:.1f} ", x, f.py(p));
      s += fmt::format(
          "<line x1='{0:.1f}' x2='{0:.1f}' y1='{1:.1f}' y2='{2:.1f}' stroke='{3}'/>"
          "<circle cx='{0:.1f}' cy='{4:.1f}' r='3' fill='{3}'><title>{5}: {6} % [{7}, {8}]</title></circle>",
          x, f.py(w.lower), f.py(w.upper), outcome_colour(o), f.py(p),
          to_string(o), percent(p), percent(w.lower), percent(w.upper));
    }
    s += fmt::format(
        "<polyline points='{}' fill='none' stroke='{}' stroke-opacity='0.6'/>",
        points, outcome_colour(o));
  }
  return s + "</svg>";
}

// Points of one cell: x, y and the outcome that colours them.
struct Dot {
  double x, y;
  SweepOutcome outcome;
  bool cross;
};

std::string scatter(const std::vector<Dot>& dots, const std::string& x_label,
                    const std::string& y_label, const std::string& title) {
  if (dots.empty()) return "";
  double x0 = dots[0].x, x1 = dots[0].x, y0 = dots[0].y, y1 = dots[0].y;
  for (const Dot& d : dots) {
    x0 = std::min(x0, d.x);
    x1 = std::max(x1, d.x);
    y0 = std::min(y0, d.y);
    y1 = std::max(y1, d.y);
  }
  const double pad = 0.05 * std::max({x1 - x0, y1 - y0, 1e-6});
  Frame f{x0 - pad, x1 + pad, y0 - pad, y1 + pad};
  std::string s = "<figure><figcaption>" + title + "</figcaption>" +
                  svg_axes(f, x_label, y_label);
  for (const Dot& d : dots) {
    if (d.cross) {
      s += fmt::format(
          "<path d='M{0:.1f} {1:.1f}l6 6m0 -6l-6 6' transform='translate(-3 -3)' stroke='#000' stroke-width='1.5'/>",
          f.px(d.x), f.py(d.y));
    } else {
      s += fmt::format("<circle cx='{:.1f}' cy='{:.1f}' r='1.6' fill='{}'/>",
                       f.px(d.x), f.py(d.y), outcome_colour(d.outcome));
    }
  }
  return s + "</svg></figure>";
}

// Every outcome some cell has, in enum order.
std::vector<SweepOutcome> outcomes_seen(const std::vector<CellSummary>& cells) {
  std::vector<SweepOutcome> outcomes;
  for (const CellSummary& s : cells)
    for (const OutcomeShare& sh : s.shares)
      if (std::find(outcomes.begin(), outcomes.end(), sh.outcome) ==
          outcomes.end())
        outcomes.push_back(sh.outcome);
  std::sort(outcomes.begin(), outcomes.end());
  return outcomes;
}

// "12.5 [5.5, 26.1]" (percent), or "0" for an outcome the cell never had.
std::string share_text(const CellSummary& cell, SweepOutcome outcome) {
  for (const OutcomeShare& sh : cell.shares)
    if (sh.outcome == outcome)
      return fmt::format("{} [{}, {}]", percent(sh.fraction),
                         percent(sh.interval.lower),
                         percent(sh.interval.upper));
  return "0";
}

}  // namespace

std::string SweepConfig::value_text(int cell, std::size_t axis) const {
  const Eigen::VectorXd& v = axes[axis].values[static_cast<std::size_t>(
      cells[static_cast<std::size_t>(cell)][axis])];
  return vector_text(v, ";");
}

std::string SweepConfig::cell_label(int cell) const {
  std::string label;
  for (std::size_t a = 0; a < axes.size(); ++a)
    label += fmt::format("{}{}={}", a ? ", " : "", axes[a].name,
                         value_text(cell, a));
  return label.empty() ? "(the task as written)" : label;
}

nlohmann::ordered_json config_json(const SweepConfig& c) {
  Json axes = Json::array();
  for (const SweepAxis& a : c.axes) {
    Json values = Json::array();
    for (const Eigen::VectorXd& v : a.values) values.push_back(vector_json(v));
    axes.push_back({{"name", a.name}, {"values", values}});
  }
  int dimension = 0;
  const double measure = target_measure(c.space, &dimension);
  return Json{
      {"task_file", c.task_file},
      {"task", c.task_name},
      {"robot", c.robot},
      {"joints", c.joints},
      {"axes", axes},
      {"design", c.paired ? "paired" : "product"},
      {"cells", c.cells},
      {"samples", c.samples},
      {"batch", c.batch},
      {"precision", c.precision},
      {"seed", c.space.seed},
      {"sampler", std::string(to_string(c.space.sampler))},
      {"start_region", std::string(to_string(c.space.starts))},
      {"start_radius", c.space.start_radius},
      {"initial_speed", c.space.initial_speed},
      {"targets", std::string(to_string(c.space.targets))},
      {"target_goal", c.target_goal},
      {"target_half_width", vector_json(c.space.half_width)},
      {"target_radius", c.space.radius},
      {"grid_nodes", c.space.grid_nodes},
      {"target_measure", measure},
      {"target_dimension", dimension},
      {"max_redraws", c.space.max_redraws},
      {"cluster_radius", c.cluster_radius},
      {"duration", c.duration},
      {"dt", c.dt},
      {"control_period", c.control_period},
      {"limits", c.limits},
      {"shard", fmt::format("{}/{}", c.shard, c.shards)},
  };
}

SweepConfig config_from_json(const nlohmann::json& j,
                             const std::string& source) {
  SweepConfig c;
  try {
    c.task_file = j.at("task_file").get<std::string>();
    c.task_name = j.at("task").get<std::string>();
    c.robot = j.at("robot").get<std::string>();
    c.joints = j.at("joints").get<std::vector<std::string>>();
    for (const auto& a : j.at("axes")) {
      SweepAxis axis;
      axis.name = a.at("name").get<std::string>();
      for (const auto& v : a.at("values"))
        axis.values.push_back(json_vector(v));
      c.axes.push_back(std::move(axis));
    }
    c.paired = j.at("design").get<std::string>() == "paired";
    c.cells = j.at("cells").get<std::vector<std::vector<int>>>();
    c.samples = j.at("samples").get<long>();
    c.batch = j.at("batch").get<long>();
    c.precision = j.at("precision").get<double>();
    c.space.seed = j.at("seed").get<std::uint64_t>();
    c.space.sampler =
        parse_enum<SweepSampler>(j.at("sampler").get<std::string>()).value();
    c.space.starts =
        parse_enum<StartRegion>(j.at("start_region").get<std::string>())
            .value();
    c.space.start_radius = j.at("start_radius").get<double>();
    c.space.initial_speed = j.at("initial_speed").get<double>();
    c.space.targets =
        parse_enum<TargetRegion>(j.at("targets").get<std::string>()).value();
    c.target_goal = j.at("target_goal").get<std::string>();
    c.space.half_width = json_vector(j.at("target_half_width"));
    c.space.radius = j.at("target_radius").get<double>();
    c.space.grid_nodes = j.at("grid_nodes").get<int>();
    c.space.max_redraws = j.at("max_redraws").get<int>();
    c.cluster_radius = j.at("cluster_radius").get<double>();
    c.duration = j.at("duration").get<double>();
    c.dt = j.at("dt").get<double>();
    c.control_period = j.at("control_period").get<double>();
    c.limits = j.at("limits").get<std::string>();
    const std::string shard = j.at("shard").get<std::string>();
    if (std::sscanf(shard.c_str(), "%d/%d", &c.shard, &c.shards) != 2)
      throw std::runtime_error("shard is not K/N");
    for (const auto& cell : c.cells)
      if (cell.size() != c.axes.size())
        throw std::runtime_error("a cell does not give every axis");
  } catch (const std::exception& e) {
    throw UsageError(fmt::format(
        "{}: not the summary.json of a natmo sweep ({}); give the folders or summary.json files that natmo sweep --shard wrote",
        source, e.what()));
  }
  return c;
}

std::string samples_csv(const SweepConfig& c,
                        const std::vector<SweepRecord>& records) {
  const bool velocity = c.space.initial_speed > 0.0;
  const bool target = c.space.targets != TargetRegion::kNone;
  std::string out = "cell";
  for (const SweepAxis& a : c.axes) out += "," + a.name;
  out += ",sample";
  for (const std::string& j : c.joints) out += ",q0_" + j;
  if (velocity)
    for (const std::string& j : c.joints) out += ",qd0_" + j;
  if (target) out += ",target_x,target_y,target_z";
  out += ",redraws,outcome,status,end_time,time_to_goal";
  for (const std::string& j : c.joints) out += ",q_" + j;
  out += ",final_x,final_y,final_z,final_error,beyond_limits,error\n";
  for (const SweepRecord& r : records) {
    out += fmt::format("{}", r.cell);
    for (std::size_t a = 0; a < c.axes.size(); ++a)
      out += fmt::format(",{}", c.value_text(r.cell, a));
    out += fmt::format(",{},{}", r.index, vector_text(r.draw.start, ","));
    if (velocity) out += fmt::format(",{}", vector_text(r.draw.velocity, ","));
    if (target) {
      const Eigen::Vector3d t = r.draw.target.value_or(Eigen::Vector3d::Zero());
      out += fmt::format(",{},{},{}", exact(t[0]), exact(t[1]), exact(t[2]));
    }
    out += fmt::format(",{},{},{},{},{}", r.draw.redraws, to_string(r.outcome),
                       to_string(r.status), exact(r.end_time),
                       r.time_to_goal ? exact(*r.time_to_goal) : "");
    for (std::size_t j = 0; j < c.joints.size(); ++j)
      out += fmt::format(",{}",
                         static_cast<Eigen::Index>(j) < r.final_q.size()
                             ? exact(r.final_q[static_cast<Eigen::Index>(j)])
                             : std::string());
    std::string error = r.error;
    std::replace(error.begin(), error.end(), ',', ';');
    std::replace(error.begin(), error.end(), '\n', ' ');
    out += fmt::format(",{},{},{},{},{},{}\n", exact(r.final_point[0]),
                       exact(r.final_point[1]), exact(r.final_point[2]),
                       exact(r.final_error), r.beyond_limits ? 1 : 0, error);
  }
  return out;
}

std::vector<SweepRecord> read_samples_csv(const SweepConfig& c,
                                          const std::string& text,
                                          const std::string& source) {
  std::istringstream in(text);
  std::string line;
  int line_number = 1;
  if (!std::getline(in, line)) throw UsageError(source + ": empty file");
  const std::vector<std::string> header = split(line, ',');
  const std::string expected_header =
      samples_csv(c, {}).substr(0, samples_csv(c, {}).size() - 1);
  if (line != expected_header) {
    throw UsageError(fmt::format(
        "{}:1: the columns are not those of this sweep's samples (expected '{}')",
        source, expected_header));
  }
  const std::size_t dof = c.joints.size();
  const bool velocity = c.space.initial_speed > 0.0;
  const bool target = c.space.targets != TargetRegion::kNone;
  std::vector<SweepRecord> records;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty()) continue;
    const std::vector<std::string> cells = split(line, ',');
    auto fail = [&](const std::string& why) {
      return UsageError(fmt::format("{}:{}: {}", source, line_number, why));
    };
    if (cells.size() != header.size())
      throw fail(fmt::format("{} columns, the header has {}", cells.size(),
                             header.size()));
    std::size_t at = 0;
    auto number = [&](const std::string& cell) {
      double v = 0.0;
      const auto [end, ec] =
          std::from_chars(cell.data(), cell.data() + cell.size(), v);
      if (ec != std::errc() || end != cell.data() + cell.size())
        throw fail(fmt::format("'{}' is not a number", cell));
      return v;
    };
    auto vector = [&](std::size_t n) {
      Eigen::VectorXd v(static_cast<Eigen::Index>(n));
      for (std::size_t k = 0; k < n; ++k)
        v[static_cast<Eigen::Index>(k)] = number(cells[at++]);
      return v;
    };
    SweepRecord r;
    r.cell = static_cast<int>(number(cells[at++]));
    if (r.cell < 0 || r.cell >= static_cast<int>(c.cells.size()))
      throw fail(fmt::format("cell {} is not one of the sweep's", r.cell));
    at += c.axes.size();
    r.index = static_cast<std::int64_t>(number(cells[at++]));
    r.draw.start = vector(dof);
    if (velocity) r.draw.velocity = vector(dof);
    if (target) r.draw.target = Eigen::Vector3d(vector(3));
    r.draw.redraws = static_cast<int>(number(cells[at++]));
    const auto outcome = parse_enum<SweepOutcome>(cells[at++]);
    const auto status = parse_enum<RunStatus>(cells[at++]);
    if (!outcome || !status) throw fail("unknown outcome or status");
    r.outcome = *outcome;
    r.status = *status;
    r.end_time = number(cells[at++]);
    if (!cells[at].empty()) r.time_to_goal = number(cells[at]);
    ++at;
    if (!cells[at].empty()) {
      r.final_q = vector(dof);
    } else {
      at += dof;
    }
    r.final_point = vector(3);
    r.final_error = number(cells[at++]);
    r.beyond_limits = cells[at++] == "1";
    r.error = cells[at++];
    r.draw.clear = r.error.rfind("no start clear", 0) != 0;
    records.push_back(std::move(r));
  }
  return records;
}

std::string summary_json(const SweepConfig& config,
                         const std::vector<CellSummary>& cells, bool complete) {
  Json out;
  out["config"] = config_json(config);
  out["complete"] = complete;
  Json list = Json::array();
  for (const CellSummary& s : cells) {
    Json parameters = Json::object();
    for (std::size_t a = 0; a < config.axes.size(); ++a)
      parameters[config.axes[a].name] =
          vector_json(config.axes[a].values[static_cast<std::size_t>(
              config.cells[static_cast<std::size_t>(s.cell)][a])]);
    Json shares = Json::object();
    for (const OutcomeShare& sh : s.shares)
      shares[std::string(to_string(sh.outcome))] = {
          {"count", sh.count},
          {"fraction", sh.fraction},
          {"interval", interval_json(sh.interval)}};
    Json clusters = Json::array();
    for (const StallCluster& cl : s.clusters)
      clusters.push_back({{"class", std::string(to_string(cl.outcome))},
                          {"count", cl.count},
                          {"share", cl.share},
                          {"interval", interval_json(cl.interval)},
                          {"q", vector_json(cl.q)},
                          {"point", vector_json(cl.point)},
                          {"first_sample", cl.first_index}});
    Json cell = {
        {"cell", s.cell},
        {"parameters", parameters},
        {"samples", s.samples},
        {"stopped_early", config.precision > 0 && s.samples < config.samples},
        {"outcomes", shares},
        {"stalls", s.stalls},
        {"beyond_limits", s.beyond_limits},
        {"stall_fraction",
         s.samples ? static_cast<double>(s.stalls) / s.samples : 0.0},
        {"stall_interval", interval_json(s.stall_interval)},
        {"equilibria", clusters}};
    if (config.space.targets != TargetRegion::kNone) {
      cell["stall_basin_measure"] = s.stall_measure;
      cell["stall_basin_measure_interval"] =
          interval_json(s.stall_measure_interval);
    }
    if (s.median_time_to_goal)
      cell["median_time_to_goal"] = *s.median_time_to_goal;
    list.push_back(std::move(cell));
  }
  out["cells"] = list;
  return format_json(out) + "\n";
}

std::string report_html(const SweepConfig& config,
                        const std::vector<SweepRecord>& records,
                        const std::vector<CellSummary>& cells) {
  const std::vector<SweepOutcome> outcomes = outcomes_seen(cells);
  std::string h =
      "<!DOCTYPE html><html><head><meta charset='utf-8'><title>natmo sweep " +
      config.task_name +
      "</title><style>body{font-family:sans-serif;margin:2em}"
      "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}"
      "figure{display:inline-block;margin:0.5em}</style></head><body>";
  h += fmt::format(
      "<h1>natmo sweep: {} ({})</h1><p>{} on {}; up to {} samples per cell, sampler {}, starts {}, targets {}, seed {}.</p>",
      config.task_name, config.task_file, config.task_name, config.robot,
      config.samples, to_string(config.space.sampler),
      to_string(config.space.starts), to_string(config.space.targets),
      config.space.seed);
  h += "<h2>Outcome fractions in % (95 % Wilson intervals)</h2>" +
       legend(outcomes) + fraction_plot(config, cells, outcomes);
  h += "<table><tr><th>cell</th><th>parameters</th><th>samples</th>";
  for (const SweepOutcome o : outcomes)
    h += fmt::format("<th>{}</th>", to_string(o));
  h += "</tr>";
  for (const CellSummary& s : cells) {
    h += fmt::format("<tr><td>{}</td><td>{}</td><td>{}</td>", s.cell,
                     config.cell_label(s.cell), s.samples);
    for (const SweepOutcome o : outcomes) {
      h += "<td>" + share_text(s, o) + "</td>";
    }
    h += "</tr>";
  }
  h += "</table>";
  const std::size_t dof = config.joints.size();
  if (dof >= 1) {
    const std::size_t j1 = dof >= 2 ? 1 : 0;
    h += "<h2>Joint space</h2><p>Starts coloured by how they ended (the "
         "basins); crosses: the stall points (final q). Joints " +
         config.joints[0] + " and " + config.joints[j1] + ".</p>";
    for (const CellSummary& s : cells) {
      std::vector<Dot> dots;
      for (const SweepRecord& r : records) {
        if (r.cell != s.cell) continue;
        dots.push_back({r.draw.start[0],
                        r.draw.start[static_cast<Eigen::Index>(j1)], r.outcome,
                        false});
      }
      for (const SweepRecord& r : records)
        if (r.cell == s.cell && is_stall(r.outcome) && r.final_q.size() > 0)
          dots.push_back({r.final_q[0],
                          r.final_q[static_cast<Eigen::Index>(j1)], r.outcome,
                          true});
      h += scatter(dots, "q " + config.joints[0] + " [rad]",
                   "q " + config.joints[j1] + " [rad]",
                   config.cell_label(s.cell));
    }
    h += "<h2>Workspace</h2><p>Where the goal point ends (x-y, base frame) "
         "for the stalled samples" +
         std::string(config.space.targets != TargetRegion::kNone
                         ? "; dots: the sampled targets, coloured by outcome"
                         : "") +
         ".</p>";
    for (const CellSummary& s : cells) {
      std::vector<Dot> dots;
      for (const SweepRecord& r : records) {
        if (r.cell != s.cell) continue;
        if (r.draw.target)
          dots.push_back(
              {(*r.draw.target)[0], (*r.draw.target)[1], r.outcome, false});
        if (is_stall(r.outcome))
          dots.push_back({r.final_point[0], r.final_point[1], r.outcome, true});
      }
      h += scatter(dots, "x [m]", "y [m]", config.cell_label(s.cell));
    }
  }
  h +=
      "<h2>Stall equilibria</h2><table><tr><th>cell</th><th>class</th>"
      "<th>samples</th><th>basin share [95 %]</th><th>q</th><th>point</th></tr>";
  for (const CellSummary& s : cells)
    for (const StallCluster& c : s.clusters)
      h += fmt::format(
          "<tr><td>{}</td><td>{}</td><td>{}</td><td>{} % [{}, {}]</td><td>{}</td><td>{}</td></tr>",
          s.cell, to_string(c.outcome), c.count, percent(c.share),
          percent(c.interval.lower), percent(c.interval.upper),
          fmt::format("{:.3f}",
                      fmt::join(c.q.data(), c.q.data() + c.q.size(), ", ")),
          fmt::format("{:.3f}",
                      fmt::join(c.point.data(), c.point.data() + 3, ", ")));
  h += "</table></body></html>\n";
  return h;
}

void print_summary_table(std::FILE* out, const SweepConfig& config,
                         const std::vector<CellSummary>& cells) {
  const std::vector<SweepOutcome> outcomes = outcomes_seen(cells);
  std::vector<std::string> headers;
  std::vector<TextTable::Align> aligns;
  for (const SweepAxis& a : config.axes) {
    headers.push_back(a.name);
    aligns.push_back(TextTable::Align::kRight);
  }
  headers.push_back("samples");
  aligns.push_back(TextTable::Align::kRight);
  for (const SweepOutcome o : outcomes) {
    headers.emplace_back(to_string(o));
    aligns.push_back(TextTable::Align::kRight);
  }
  headers.emplace_back("stalled [95 %]");
  aligns.push_back(TextTable::Align::kRight);
  headers.emplace_back("equilibria");
  aligns.push_back(TextTable::Align::kRight);
  headers.emplace_back("beyond limits");
  aligns.push_back(TextTable::Align::kRight);
  TextTable table(headers, aligns);
  for (const CellSummary& s : cells) {
    std::vector<std::string> row;
    for (std::size_t a = 0; a < config.axes.size(); ++a)
      row.push_back(config.value_text(s.cell, a));
    row.push_back(fmt::format("{}", s.samples));
    for (const SweepOutcome o : outcomes) {
      row.push_back(share_text(s, o));
    }
    row.push_back(fmt::format(
        "{} [{}, {}]",
        percent(s.samples ? static_cast<double>(s.stalls) / s.samples : 0.0),
        percent(s.stall_interval.lower), percent(s.stall_interval.upper)));
    row.push_back(fmt::format("{}", s.clusters.size()));
    row.push_back(fmt::format("{}", s.beyond_limits));
    table.add_row(std::move(row));
  }
  fmt::print(out, "outcome fractions in % [95 % Wilson interval]:\n");
  table.print(out);
  int dimension = 0;
  const double measure = target_measure(config.space, &dimension);
  if (config.space.targets != TargetRegion::kNone) {
    fmt::print(out, "stall basin in target space ({} region of {} m^{}):\n",
               to_string(config.space.targets), exact(measure), dimension);
    for (const CellSummary& s : cells)
      fmt::print(out, "  {}: {:.4g} m^{} [{:.4g}, {:.4g}]\n",
                 config.cell_label(s.cell), s.stall_measure, dimension,
                 s.stall_measure_interval.lower,
                 s.stall_measure_interval.upper);
  }
}

}  // namespace natmo::cli
