#include "planner/floor.h"

#include <algorithm>
#include <cassert>
#include <cstddef>

namespace interrap::planner {

std::vector<CellRect> merge_cells(std::span<const std::uint8_t> mask, int w, int h) {
  assert(mask.size() == static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
  struct Run {
    int x0, x1, y0;
  };
  std::vector<CellRect> rects;
  std::vector<Run> open;  // runs still growing upwards, from the previous row
  for (int y = 0; y <= h; ++y) {
    std::vector<Run> row;
    for (int x = 0; y < h && x < w;) {
      if (!mask[static_cast<std::size_t>(y) * w + x]) {
        ++x;
        continue;
      }
      int end = x;
      while (end < w && mask[static_cast<std::size_t>(y) * w + end])
        ++end;
      row.push_back(Run{x, end, y});
      x = end;
    }
    for (const Run& o : open) {
      auto same =
          std::find_if(row.begin(), row.end(), [&](const Run& r) { return r.x0 == o.x0 && r.x1 == o.x1; });
      if (same != row.end()) {
        same->y0 = o.y0;  // grows on
      } else {
        rects.push_back(CellRect{o.x0, o.y0, o.x1, y});
      }
    }
    open = std::move(row);
  }
  return rects;
}

}  // namespace interrap::planner
