#include "teleop/report_html.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

namespace ulna::teleop {
namespace {

using nlohmann::json;

std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else o += c;
  }
  return o;
}

std::string num(double v, int digits = 4) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

struct Line {
  std::string name, color;
  std::vector<double> y;  // NaN: no value
};

std::vector<double> values(const json& a) {
  std::vector<double> v;
  for (const auto& x : a) v.push_back(x.is_number() ? x.get<double>() : std::nan(""));
  return v;
}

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

void table_rows(std::ostringstream& s, const json& j, const std::string& prefix) {
  for (const auto& [k, v] : j.items()) {
    if (k == "series" || k == "thresholds") continue;
    const std::string key = prefix.empty() ? k : prefix + "." + k;
    if (v.is_object()) {
      table_rows(s, v, key);
    } else {
      s << "<tr><td>" << esc(key) << "</td><td>" << esc(v.is_number_float() ? num(v.get<double>(), 6) : v.dump())
        << "</td></tr>";
    }
  }
}

}  // namespace

std::vector<std::pair<double, double>> avoidance_episodes(const json& r) {
  std::vector<std::pair<double, double>> out;
  if (!r.contains("series")) return out;
  const auto t = values(r["series"]["t"]), a = values(r["series"]["scale_right"]), b = values(r["series"]["scale_left"]);
  bool in = false;
  double start = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const bool active = a[i] < 1.0 || b[i] < 1.0;
    if (active && !in) start = i ? t[i - 1] : t[i];
    if (!active && in) out.emplace_back(start, t[i]);
    in = active;
  }
  if (in && !t.empty()) out.emplace_back(start, t.back());
  return out;
}

std::string report_html(const json& r) {
  std::ostringstream s;
  const std::string name = r.value("scenario", "run");
  s << "<!doctype html><html><head><meta charset='utf-8'><title>ulna run report: " << esc(name) << "</title><style>"
    << "body{font:14px sans-serif;margin:24px;color:#222} h1{font-size:20px} table{border-collapse:collapse;margin:12px 0}"
    << "td{border:1px solid #ddd;padding:3px 8px;font-family:monospace} .plot{display:block;margin:8px 0}"
    << ".title{font-weight:bold;font-size:14px} .tick{font-size:11px;fill:#555} .frame{fill:none;stroke:#999}"
    << ".grid{stroke:#eee} .mark{stroke:#c00;stroke-dasharray:4 3} .line{fill:none;stroke-width:1.6}"
    << ".episode{fill:#ffb347;opacity:0.35} .note{color:#555}</style></head><body>";
  s << "<h1>ulna run report: " << esc(name) << "</h1>";
  const auto episodes = avoidance_episodes(r);
  s << "<p class='note'>" << r.value("mode", "") << ", gains " << r.value("gains", "") << ", avoidance "
    << (r.value("avoidance_enabled", true) ? "on" : "off") << "; " << episodes.size()
    << " avoidance episodes, shaded orange on every plot.</p>";
  if (r.contains("series")) {
    const json& sr = r["series"];
    const auto t = values(sr["t"]);
    const double d_stop = r.contains("thresholds") ? r["thresholds"].value("d_stop", 0.01) : 0.01;
    const double d_slow = r.contains("thresholds") ? r["thresholds"].value("d_slow", 0.05) : 0.05;
    std::vector<Line> dist = {{"arm_arm", "#1f77b4", values(sr["min_arm_arm"])},
                              {"arm_hand", "#2ca02c", values(sr["min_arm_hand"])},
                              {"hand_hand", "#d62728", values(sr["min_hand_hand"])},
                              {"body", "#9467bd", values(sr["min_body"])}};
    s << plot("Minimum distance per category [m]", t, dist, episodes, -0.02, 0.3,
              {{d_stop, "d_stop"}, {d_slow, "d_slow"}});
    s << plot("Avoidance scale (1 free, 0 stopped)", t,
              {{"right arm", "#1f77b4", values(sr["scale_right"])}, {"left arm", "#ff7f0e", values(sr["scale_left"])}},
              episodes, 0.0, 1.05);
    auto err = values(sr["joint_error_rad"]);
    double emax = 0.01;
    for (double e : err) emax = std::isnan(e) ? emax : std::max(emax, e);
    s << plot("Joint tracking error, RMS over the arm joints [rad]", t, {{"robot - target", "#2ca02c", err}}, episodes, 0.0,
              emax * 1.1);
    auto cyc = values(sr["cycle_us"]);
    double cmax = 50;
    for (double c : cyc) cmax = std::isnan(c) ? cmax : std::max(cmax, c);
    s << plot("Control cycle time, worst per 20 ms [us]", t, {{"cycle", "#8c564b", cyc}}, episodes, 0.0, cmax * 1.1,
              {{100.0, "100 us"}});
  } else {
    s << "<p>This report has no time series (it was written by an older ulna).</p>";
  }
  s << "<h2>Summary</h2><table>";
  table_rows(s, r, "");
  s << "</table></body></html>\n";
  return s.str();
}

}  // namespace ulna::teleop
