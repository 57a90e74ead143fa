// A rectangle of image pixels, top row first: the detector's region of interest and the part of a
// frame the camera renders, reads back and adds noise to.
#pragma once

#include <algorithm>

namespace bacsim::sim {

// Pixel rectangle [x0, x1) x [y0, y1).
struct PixelRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool Empty() const { return x1 <= x0 || y1 <= y0; }
  int Area() const { return Empty() ? 0 : (x1 - x0) * (y1 - y0); }
  // Grown by margin_px on every side and clipped to a width_px x height_px image.
  PixelRect GrownClipped(int margin_px, int width_px, int height_px) const {
    return PixelRect{std::max(0, x0 - margin_px), std::max(0, y0 - margin_px), std::min(width_px, x1 + margin_px),
                     std::min(height_px, y1 + margin_px)};
  }
};

}  // namespace bacsim::sim
