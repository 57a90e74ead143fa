// Tag board layout and its texture, drawn from the tag36h11 family's code bits.
#include "bacsim/sim/tag_board.h"

#include "bacsim/sim/camera.h"

#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>

#include <cmath>
#include <memory>
#include <stdexcept>

namespace bacsim::sim {
namespace {

// tag36h11 geometry in cells: the black border's outer edge is kBorderCells wide.
constexpr int kBorderCells = 8;

// Rounds a length to whole cells (at least min_cells), so every tag edge lies on the cell grid and
// any integer number of texture pixels per cell draws the layout exactly.
int ToCells(double length_m, double cell_m, int min_cells, const char* what) {
  if (!(length_m >= 0.0)) {
    throw std::invalid_argument(std::string("MakeTagBoard: ScreenParams.") + what + " must be >= 0, got " +
                                std::to_string(length_m));
  }
  const int n = static_cast<int>(std::lround(length_m / cell_m));
  return n < min_cells ? min_cells : n;
}

struct FamilyDeleter {
  void operator()(apriltag_family_t* f) const { tag36h11_destroy(f); }
};

}  // namespace

std::array<Eigen::Vector3d, 4> TagBoard::CornersW(int j) const {
  if (j < 0 || j >= static_cast<int>(centers_w.size())) {
    throw std::out_of_range("TagBoard::CornersW: tag index " + std::to_string(j) + " not in [0, " +
                            std::to_string(centers_w.size()) + ")");
  }
  // Tag-frame corners (-s,+s), (+s,+s), (+s,-s), (-s,-s); R_w_tag = diag(1, -1, -1).
  const double s = 0.5 * params.tag_size_m;
  const Eigen::Vector3d& c = centers_w[j];
  return {c + Eigen::Vector3d(-s, -s, 0.0), c + Eigen::Vector3d(s, -s, 0.0), c + Eigen::Vector3d(s, s, 0.0),
          c + Eigen::Vector3d(-s, s, 0.0)};
}

TagBoard MakeTagBoard(const ScreenParams& params) {
  if (!(params.tag_size_m > 0.0)) {
    throw std::invalid_argument("MakeTagBoard: ScreenParams.tag_size_m must be > 0, got " +
                                std::to_string(params.tag_size_m));
  }
  if (params.rows < 1 || params.cols < 1 || params.rows * params.cols > 587) {
    throw std::invalid_argument("MakeTagBoard: ScreenParams.rows x cols must be 1..587 tags, got " +
                                std::to_string(params.rows) + " x " + std::to_string(params.cols));
  }
  const double cell_m = params.tag_size_m / kBorderCells;
  // A white ring of one cell around each tag is part of the tag (total_width 10).
  const int gap_cells = ToCells(params.gap_m, cell_m, 2, "gap_m");
  const int margin_cells = ToCells(params.margin_m, cell_m, 1, "margin_m");

  TagBoard board;
  board.params = params;
  board.params.gap_m = gap_cells * cell_m;
  board.params.margin_m = margin_cells * cell_m;
  const int array_w_cells = params.cols * kBorderCells + (params.cols - 1) * gap_cells;
  const int array_h_cells = params.rows * kBorderCells + (params.rows - 1) * gap_cells;
  board.width_m = (array_w_cells + 2 * margin_cells) * cell_m;
  board.height_m = (array_h_cells + 2 * margin_cells) * cell_m;
  for (int r = 0; r < params.rows; ++r) {
    for (int c = 0; c < params.cols; ++c) {
      const double x_cells = -0.5 * array_w_cells + c * (kBorderCells + gap_cells) + 0.5 * kBorderCells;
      const double y_cells = 0.5 * array_h_cells - r * (kBorderCells + gap_cells) - 0.5 * kBorderCells;
      board.ids.push_back(r * params.cols + c);
      board.centers_w.emplace_back(x_cells * cell_m, y_cells * cell_m, 0.0);
    }
  }
  return board;
}

void WriteTagBoardPng(const TagBoard& board, int px_per_cell, const std::string& path) {
  if (px_per_cell < 1) {
    throw std::invalid_argument("WriteTagBoardPng: px_per_cell must be >= 1, got " + std::to_string(px_per_cell));
  }
  if (board.ids.size() != board.centers_w.size() || board.ids.empty()) {
    throw std::invalid_argument("WriteTagBoardPng: board has " + std::to_string(board.ids.size()) + " ids and " +
                                std::to_string(board.centers_w.size()) + " centres");
  }
  std::unique_ptr<apriltag_family_t, FamilyDeleter> family(tag36h11_create());
  const double cell_m = board.params.tag_size_m / kBorderCells;
  const double texel_m = cell_m / px_per_cell;
  const int width_px = static_cast<int>(std::lround(board.width_m / texel_m));
  const int height_px = static_cast<int>(std::lround(board.height_m / texel_m));
  std::vector<unsigned char> image(static_cast<size_t>(width_px) * height_px, 255);

  const int offset = (family->total_width - family->width_at_border) / 2;
  for (size_t j = 0; j < board.ids.size(); ++j) {
    const int id = board.ids[j];
    if (id < 0 || id >= static_cast<int>(family->ncodes)) {
      throw std::invalid_argument("WriteTagBoardPng: tag id " + std::to_string(id) + " at index " + std::to_string(j) +
                                  " is not in tag36h11 (0.." + std::to_string(family->ncodes - 1) + ")");
    }
    // Cell grid of the tag (total_width cells, white ring outside the black border ring), row 0
    // at the top of the tag as seen on the screen.
    const int n = family->total_width;
    std::vector<unsigned char> cells(static_cast<size_t>(n) * n, 255);
    for (int y = offset; y < n - offset; ++y) {
      for (int x = offset; x < n - offset; ++x) cells[y * n + x] = 0;
    }
    const uint64_t code = family->codes[id];
    for (uint32_t i = 0; i < family->nbits; ++i) {
      const bool white = (code >> (family->nbits - 1 - i)) & 1u;
      const int x = static_cast<int>(family->bit_x[i]) + offset;
      const int y = static_cast<int>(family->bit_y[i]) + offset;
      cells[y * n + x] = white ? 255 : 0;
    }
    // Top-left texel of the tag's cell grid: image right = +x, image up = +y of {W}.
    const Eigen::Vector3d& c = board.centers_w[j];
    const double left_m = c.x() - 0.5 * n * cell_m + 0.5 * board.width_m;
    const double top_m = 0.5 * board.height_m - (c.y() + 0.5 * n * cell_m);
    const int x0 = static_cast<int>(std::lround(left_m / texel_m));
    const int y0 = static_cast<int>(std::lround(top_m / texel_m));
    for (int cy = 0; cy < n; ++cy) {
      for (int cx = 0; cx < n; ++cx) {
        for (int py = 0; py < px_per_cell; ++py) {
          const int y = y0 + cy * px_per_cell + py;
          if (y < 0 || y >= height_px) continue;
          for (int px = 0; px < px_per_cell; ++px) {
            const int x = x0 + cx * px_per_cell + px;
            if (x < 0 || x >= width_px) continue;
            image[static_cast<size_t>(y) * width_px + x] = cells[cy * n + cx];
          }
        }
      }
    }
  }

  WriteGreyPng(image.data(), width_px, height_px, path);
}

}  // namespace bacsim::sim
