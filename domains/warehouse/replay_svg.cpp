#include "warehouse/replay_svg.h"

#include <cstdio>

namespace interrap::warehouse {

std::string agent_colour(std::size_t agent) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "hsl(%d,70%%,45%%)", static_cast<int>((agent * 137.508)) % 360);
  return buffer;
}

std::string replay_svg(const GridMap& map, const std::vector<Cell>& goals, const Plan& plan,
                       double seconds_per_step) {
  const int w = map.width * kCellPixels;
  const int h = map.height * kCellPixels;
  std::string out;
  out += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(w) + "\" height=\"" +
         std::to_string(h) + "\" viewBox=\"0 0 " + std::to_string(w) + " " + std::to_string(h) + "\">\n";
  out +=
      "<rect width=\"" + std::to_string(w) + "\" height=\"" + std::to_string(h) + "\" fill=\"#f4f4f4\"/>\n";
  out += "<g fill=\"#444\">\n";
  for (int y = 0; y < map.height; ++y) {
    // One rectangle per run of blocked cells in a row keeps the file small.
    for (int x = 0; x < map.width;) {
      if (map.free(x, y)) {
        ++x;
        continue;
      }
      int end = x;
      while (end < map.width && !map.free(end, y))
        ++end;
      out += "<rect x=\"" + std::to_string(x * kCellPixels) + "\" y=\"" + std::to_string(y * kCellPixels) +
             "\" width=\"" + std::to_string((end - x) * kCellPixels) + "\" height=\"" +
             std::to_string(kCellPixels) + "\"/>\n";
      x = end;
    }
  }
  out += "</g>\n";
  const std::size_t agents = plan.empty() ? 0 : plan.front().size();
  const std::size_t steps = plan.size();
  char duration[32];
  std::snprintf(duration, sizeof duration, "%gs", seconds_per_step * static_cast<double>(steps));
  const auto centre = [](int v) { return std::to_string(v * kCellPixels + kCellPixels / 2); };
  for (std::size_t i = 0; i < agents && i < goals.size(); ++i) {
    const std::string c = agent_colour(i);
    const int gx = goals[i].x * kCellPixels;
    const int gy = goals[i].y * kCellPixels;
    out += "<path d=\"M" + std::to_string(gx + 1) + " " + std::to_string(gy + 1) + "l" +
           std::to_string(kCellPixels - 2) + " " + std::to_string(kCellPixels - 2) + "m0 -" +
           std::to_string(kCellPixels - 2) + "l-" + std::to_string(kCellPixels - 2) + " " +
           std::to_string(kCellPixels - 2) + "\" stroke=\"" + c + "\" stroke-width=\"1.5\"/>\n";
  }
  for (std::size_t i = 0; i < agents; ++i) {
    std::string xs;
    std::string ys;
    for (std::size_t t = 0; t < steps; ++t) {
      if (t != 0) {
        xs += ';';
        ys += ';';
      }
      xs += centre(plan[t][i].x);
      ys += centre(plan[t][i].y);
    }
    out += "<circle id=\"a" + std::to_string(i) + "\" cx=\"" + centre(plan[0][i].x) + "\" cy=\"" +
           centre(plan[0][i].y) + "\" r=\"" + std::to_string(kCellPixels * 2 / 5) + "\" fill=\"" +
           agent_colour(i) + "\">";
    if (steps > 1) {
      out += "<animate attributeName=\"cx\" dur=\"" + std::string(duration) + "\" values=\"" + xs +
             "\" fill=\"freeze\"/><animate attributeName=\"cy\" dur=\"" + std::string(duration) +
             "\" values=\"" + ys + "\" fill=\"freeze\"/>";
    }
    out += "</circle>\n";
  }
  out += "</svg>\n";
  return out;
}

}  // namespace interrap::warehouse
