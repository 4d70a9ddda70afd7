#include "teleop/report_html.hpp"

#include "io/json_input.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#ifdef ULNA_HAVE_UPLOT
#include "report_assets.hpp"
#endif

namespace ulna::teleop {
namespace {

using io::member;

using nlohmann::json;

/// Text for HTML elements and quoted attributes.
std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<')
      o += "&lt;";
    else if (c == '>')
      o += "&gt;";
    else if (c == '&')
      o += "&amp;";
    else if (c == '\'')
      o += "&#39;";
    else if (c == '"')
      o += "&quot;";
    else
      o += c;
  }
  return o;
}

std::string num(double v, int digits = 4) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

/// A series as numbers (null: NaN); absent: empty.
std::vector<double> values(const std::optional<std::vector<double>>& a) { return a.value_or(std::vector<double>{}); }
std::vector<double> values(const std::optional<std::vector<Nullable<double>>>& a) {
  std::vector<double> v;
  if (!a) return v;
  v.reserve(a->size());
  for (const auto& x : *a) v.push_back(x.value_or(std::nan("")));
  return v;
}

/// A threshold of the report's, or its default.
double threshold(const RunReport& r, std::optional<double> ThresholdsReport::*which, double fallback) {
  if (!r.thresholds) return fallback;
  const std::optional<double>& v = (*r.thresholds).*which;
  return v && std::isfinite(*v) ? *v : fallback;
}

#ifndef ULNA_HAVE_UPLOT
/// The plots as inline SVG (built without uPlot).
struct Line {
  std::string name, color;
  std::vector<double> y;  // NaN: no value
};

std::string plot(const std::string& title, const std::vector<double>& t, const std::vector<Line>& lines,
                 const std::vector<std::pair<double, double>>& shaded, double y_lo, double y_hi,
                 const std::vector<std::pair<double, std::string>>& marks = {}) {
  const double W = 900, H = 230, L = 70, R = 170, T = 30, B = 35;
  const double t0 = t.empty() ? 0 : t.front(), t1 = t.empty() ? 1 : std::max(t.back(), t0 + 1e-9);
  auto X = [&](double x) { return L + (x - t0) / (t1 - t0) * (W - L - R); };
  auto Y = [&](double y) { return T + (1 - (std::clamp(y, y_lo, y_hi) - y_lo) / (y_hi - y_lo)) * (H - T - B); };
  std::ostringstream s;
  s << "<svg xmlns='http://www.w3.org/2000/svg' width='" << W << "' height='" << H << "' class='plot'>";
  s << "<text x='" << L << "' y='18' class='title'>" << esc(title) << "</text>";
  for (const auto& [a, b] : shaded) {
    s << "<rect x='" << X(a) << "' y='" << T << "' width='" << std::max(1.0, X(b) - X(a)) << "' height='" << H - T - B
      << "' class='episode'/>";
  }
  s << "<rect x='" << L << "' y='" << T << "' width='" << W - L - R << "' height='" << H - T - B << "' class='frame'/>";
  for (int k = 0; k <= 4; ++k) {
    const double y = y_lo + (y_hi - y_lo) * k / 4, x = t0 + (t1 - t0) * k / 4;
    s << "<text x='" << L - 6 << "' y='" << Y(y) + 4 << "' class='tick' text-anchor='end'>" << num(y, 3) << "</text>";
    s << "<line x1='" << L << "' x2='" << W - R << "' y1='" << Y(y) << "' y2='" << Y(y) << "' class='grid'/>";
    s << "<text x='" << X(x) << "' y='" << H - B + 16 << "' class='tick' text-anchor='middle'>" << num(x, 3) << " s</text>";
  }
  for (const auto& [y, label] : marks) {
    s << "<line x1='" << L << "' x2='" << W - R << "' y1='" << Y(y) << "' y2='" << Y(y) << "' class='mark'/>";
    s << "<text x='" << W - R + 4 << "' y='" << Y(y) + 4 << "' class='tick'>" << esc(label) << "</text>";
  }
  int legend = 0;
  for (const auto& line : lines) {
    s << "<polyline class='line' stroke='" << line.color << "' points='";
    for (std::size_t i = 0; i < t.size() && i < line.y.size(); ++i) {
      if (std::isnan(line.y[i])) continue;
      s << X(t[i]) << ',' << Y(line.y[i]) << ' ';
    }
    s << "'/>";
    const double ly = T + 14 + 18 * legend++;
    s << "<line x1='" << W - R + 60 << "' x2='" << W - R + 80 << "' y1='" << ly - 4 << "' y2='" << ly - 4 << "' stroke='"
      << line.color << "' stroke-width='3'/>";
    s << "<text x='" << W - R + 84 << "' y='" << ly << "' class='tick'>" << esc(line.name) << "</text>";
  }
  s << "</svg>\n";
  return s.str();
}
#endif

/// The unit of a report key, from its name (docs/teleoperation.md's keys), or "".
std::string unit_of(const std::string& key) {
  auto ends = [&](const char* s) {
    const std::string e(s);
    return key.size() >= e.size() && key.compare(key.size() - e.size(), e.size(), e) == 0;
  };
  if (key.rfind("feedback.", 0) == 0) return "N";
  if (key.rfind("min_distance.", 0) == 0 || key.rfind("thresholds.", 0) == 0) return "m";
  if (key.rfind("cycle_us.", 0) == 0 || ends("_us") || key.find("latency_us") != std::string::npos) return "µs";
  if (ends("_rad") || ends(".rad")) return "rad";
  if (ends("_nm") || ends(".nm")) return "N m";
  if (ends("_ms")) return "ms";
  if (ends("_m")) return "m";
  if (ends("_s")) return "s";
  return "";
}

/// The summary's groups, by the key's first part; the rest under "other".
std::string group_of(const std::string& key) {
  const std::string head = key.substr(0, key.find('.'));
  static const std::vector<std::pair<std::string, std::vector<std::string>>> groups = {
      {"run", {"scenario", "model", "mode", "gains", "avoidance_enabled", "modes_at_end", "loop_priority"}},
      {"tracking", {"tracking"}},
      {"safety",
       {"self_contacts", "table_contacts", "min_distance", "avoidance", "safe_stops", "nan_commands", "max_command_step",
        "interlocks", "interlock_stops", "command_faults", "thresholds"}},
      {"input", {"input"}},
      {"timing", {"cycle_us", "cycles", "duration_s", "wall_s", "deadline_misses"}},
      {"hands and objects", {"objects", "feedback"}},
  };
  for (const auto& [g, heads] : groups) {
    if (std::find(heads.begin(), heads.end(), head) != heads.end()) return g;
  }
  return "other";
}

void flatten(const json& j, const std::string& prefix, std::vector<std::pair<std::string, const json*>>& out) {
  for (const auto& [k, v] : j.items()) {
    if (prefix.empty() && k == "series") continue;
    const std::string key = prefix.empty() ? k : prefix + "." + k;
    if (v.is_object()) {
      flatten(v, key, out);
    } else {
      out.emplace_back(key, &v);
    }
  }
}

/// The summary, grouped (run, tracking, safety, input, timing, hands and objects, other), with units.
void summary_tables(std::ostringstream& s, const json& r) {
  if (!r.is_object()) return;
  std::vector<std::pair<std::string, const json*>> all;
  flatten(r, "", all);
  for (const char* g : {"run", "tracking", "safety", "input", "timing", "hands and objects", "other"}) {
    std::ostringstream rows;
    for (const auto& [key, v] : all) {
      if (group_of(key) != g) continue;
      const std::string unit = unit_of(key);
      rows << "<tr><td>" << esc(key) << "</td><td>"
           << esc(v->is_number_float() ? num(v->get<double>(), 6) : v->dump(-1, ' ', false, json::error_handler_t::replace))
           << "</td><td>" << esc(unit) << "</td></tr>";
    }
    if (!rows.str().empty()) s << "<h3>" << g << "</h3><table>" << rows.str() << "</table>";
  }
}

#ifdef ULNA_HAVE_UPLOT
/// A number as JSON for a script block: null for NaN and infinities (no strings, so never a '<').
void json_number(std::ostringstream& s, double v) {
  if (std::isfinite(v)) {
    char b[32];
    std::snprintf(b, sizeof b, "%.9g", v);
    s << b;
  } else {
    s << "null";
  }
}

void json_numbers(std::ostringstream& s, const std::vector<double>& v) {
  s << '[';
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i) s << ',';
    json_number(s, v[i]);
  }
  s << ']';
}

/// The plots with uPlot: time in s, units, legends, labelled thresholds, the cycle time on a log
/// scale, avoidance episodes shaded (a drawClear hook).
constexpr const char* kCharts = R"JS(
const D = JSON.parse(document.getElementById('ulna-data').textContent);
const shade = { hooks: { drawClear: [u => {
  const c = u.ctx; c.save(); c.fillStyle = 'rgba(255,179,71,0.35)';
  for (const [a, b] of D.episodes) {
    const x0 = u.valToPos(a, 'x', true), x1 = u.valToPos(b, 'x', true);
    c.fillRect(x0, u.bbox.top, Math.max(1, x1 - x0), u.bbox.height);
  }
  c.restore();
}] } };
const flat = v => D.t.map(() => v);
const line = (label, stroke) => ({ label, stroke, width: 1.5, points: { show: false } });
const mark = (label, stroke) => ({ label, stroke, width: 1, dash: [6, 4], points: { show: false } });
function chart(title, yLabel, series, data, y) {
  const div = document.createElement('div');
  div.className = 'chart';
  document.getElementById('plots').appendChild(div);
  new uPlot({ title, width: 900, height: 260, scales: { x: { time: false }, y: y || {} },
              axes: [{ label: 'time [s]' }, { label: yLabel }], series: [{ label: 't [s]' }, ...series], plugins: [shade] },
            [D.t, ...data], div);
}
chart('Minimum distance per category', 'distance [m]',
      [line('arm–arm', '#1f77b4'), line('arm–hand', '#2ca02c'), line('hand–hand', '#d62728'), line('body', '#9467bd'),
       mark('d_stop ' + D.d_stop + ' m', '#c00'), mark('d_slow ' + D.d_slow + ' m', '#e69500')],
      [...D.dist, flat(D.d_stop), flat(D.d_slow)], { range: [0, 0.3] });
chart('Avoidance scale (1 free, 0 stopped)', 'scale', [line('right arm', '#1f77b4'), line('left arm', '#ff7f0e')],
      D.scale, { range: [0, 1.05] });
chart('Joint tracking error, RMS over the arm joints', 'error [rad]', [line('robot − target', '#2ca02c')], [D.err]);
chart('Control cycle time, worst per 20 ms (log scale)', 'cycle [µs]',
      [line('cycle', '#8c564b'), mark('1 ms control period', '#c00')],
      [D.cycle.map(v => (v == null ? null : Math.max(v, 0.1))), flat(1000)], { distr: 3 });
)JS";
#endif

/// The page's head: its title (name) and style sheet.
void html_head(std::ostringstream& s, const std::string& name) {
  s << "<!doctype html><html><head><meta charset='utf-8'><title>ulna run report: " << esc(name) << "</title><style>"
    << "body{font:14px sans-serif;margin:24px;color:#222} h1{font-size:20px} table{border-collapse:collapse;margin:12px 0}"
    << "td{border:1px solid #ddd;padding:3px 8px;font-family:monospace} .plot{display:block;margin:8px 0}"
    << ".title{font-weight:bold;font-size:14px} .tick{font-size:11px;fill:#555} .frame{fill:none;stroke:#999}"
    << ".grid{stroke:#eee} .mark{stroke:#c00;stroke-dasharray:4 3} .line{fill:none;stroke-width:1.6}"
    << ".episode{fill:#ffb347;opacity:0.35} .note{color:#555} h3{font-size:15px;margin:14px 0 2px}"
#ifdef ULNA_HAVE_UPLOT
    << ".chart{margin:10px 0}" << assets::kUplotCss
#endif
    << "</style></head><body>";
}

#ifdef ULNA_HAVE_UPLOT
/// The plots of the report's series (sr), drawn by uPlot from a data block of numbers only (no
/// string of the report goes into a script).
void plots(std::ostringstream& s, const RunReport& r, const SeriesReport& sr,
           const std::vector<std::pair<double, double>>& episodes) {
  std::ostringstream d;
  d << "{\"t\":";
  json_numbers(d, values(sr.t));
  d << ",\"dist\":[";
  const std::optional<std::vector<Nullable<double>>>* dist[] = {&sr.min_arm_arm, &sr.min_arm_hand, &sr.min_hand_hand,
                                                                &sr.min_body};
  for (int i = 0; i < 4; ++i) {
    if (i) d << ',';
    json_numbers(d, values(*dist[i]));
  }
  d << "],\"scale\":[";
  json_numbers(d, values(sr.scale_right));
  d << ',';
  json_numbers(d, values(sr.scale_left));
  d << "],\"err\":";
  json_numbers(d, values(sr.joint_error_rad));
  d << ",\"cycle\":";
  json_numbers(d, values(sr.cycle_us));
  d << ",\"episodes\":[";
  for (std::size_t i = 0; i < episodes.size(); ++i) {
    if (i) d << ',';
    json_numbers(d, {episodes[i].first, episodes[i].second});
  }
  d << "],\"d_stop\":";
  json_number(d, threshold(r, &ThresholdsReport::d_stop, 0.01));
  d << ",\"d_slow\":";
  json_number(d, threshold(r, &ThresholdsReport::d_slow, 0.05));
  d << '}';
  s << "<div id='plots'></div><script type='application/json' id='ulna-data'>" << d.str() << "</script>"
    << "<script>" << assets::kUplotJs << "</script><script>" << kCharts << "</script>";
}
#else
/// The plots of the report's series (sr), as inline SVG.
void plots(std::ostringstream& s, const RunReport& r, const SeriesReport& sr,
           const std::vector<std::pair<double, double>>& episodes) {
  const auto t = values(sr.t);
  const double d_stop = threshold(r, &ThresholdsReport::d_stop, 0.01);
  const double d_slow = threshold(r, &ThresholdsReport::d_slow, 0.05);
  std::vector<Line> dist = {{"arm_arm", "#1f77b4", values(sr.min_arm_arm)},
                            {"arm_hand", "#2ca02c", values(sr.min_arm_hand)},
                            {"hand_hand", "#d62728", values(sr.min_hand_hand)},
                            {"body", "#9467bd", values(sr.min_body)}};
  s << plot("Minimum distance per category [m]", t, dist, episodes, -0.02, 0.3, {{d_stop, "d_stop"}, {d_slow, "d_slow"}});
  s << plot("Avoidance scale (1 free, 0 stopped)", t,
            {{"right arm", "#1f77b4", values(sr.scale_right)}, {"left arm", "#ff7f0e", values(sr.scale_left)}}, episodes, 0.0,
            1.05);
  auto err = values(sr.joint_error_rad);
  double emax = 0.01;
  for (double e : err) emax = std::isnan(e) ? emax : std::max(emax, e);
  s << plot("Joint tracking error, RMS over the arm joints [rad]", t, {{"robot - target", "#2ca02c", err}}, episodes, 0.0,
            emax * 1.1);
  auto cyc = values(sr.cycle_us);
  double cmax = 50;
  for (double c : cyc) cmax = std::isnan(c) ? cmax : std::max(cmax, c);
  s << plot("Control cycle time, worst per 20 ms [us]", t, {{"cycle", "#8c564b", cyc}}, episodes, 0.0, cmax * 1.1,
            {{100.0, "100 us"}});
}
#endif

}  // namespace

std::vector<std::pair<double, double>> avoidance_episodes(const RunReport& r) {
  std::vector<std::pair<double, double>> out;
  const SeriesReport sr = r.series.value_or(SeriesReport{});
  const auto t = values(sr.t), a = values(sr.scale_right), b = values(sr.scale_left);
  const std::size_t n = std::min({t.size(), a.size(), b.size()});  // a shorter series ends the episodes there
  bool in = false;
  double start = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const bool active = a[i] < 1.0 || b[i] < 1.0;
    if (active && !in) start = i ? t[i - 1] : t[i];
    if (!active && in) out.emplace_back(start, t[i]);
    in = active;
  }
  if (in && n > 0) out.emplace_back(start, t[n - 1]);
  return out;
}

std::string run_report_problem(const RunReport& r) {
  if (r.duration_s || r.cycles || r.tracking || r.series) return "";
  return "an object without any of a run report's fields (duration_s, cycles, tracking, series)";
}

std::string report_html(const RunReport& r) {
  if (const std::string why = run_report_problem(r); !why.empty()) throw std::invalid_argument("not a run report: " + why);
  std::ostringstream s;
  const std::string name = r.scenario.value_or("run");
  html_head(s, name);
  s << "<h1>ulna run report: " << esc(name) << "</h1>";
  const auto episodes = avoidance_episodes(r);
  s << "<p class='note'>" << esc(r.mode.value_or("")) << ", gains " << esc(r.gains.value_or("")) << ", avoidance "
    << (r.avoidance_enabled.value_or(true) ? "on" : "off") << "; " << episodes.size()
    << " avoidance episodes, shaded orange on every plot.</p>";
  if (r.series) {
    plots(s, r, *r.series, episodes);
  } else {
    s << "<p>This report has no time series (it was written by an older ulna).</p>";
  }
  s << "<h2>Summary</h2>";
  summary_tables(s, to_json(r));
  s << "</body></html>\n";
  return s.str();
}

}  // namespace ulna::teleop
