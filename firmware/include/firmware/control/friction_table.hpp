// The friction table (9/10; Armstrong's table-based compensation): the break-away force f_s(x) and the Coulomb
// friction f_c(x) per direction, mapped over the travel by the calibration pass (axis/friction_map.hpp) into nodes
// every cell_counts counts from start_counts, and interpolated linearly between them. Every compensator then takes
// its estimate at the current position from it (Compensator::set_table): Eq. (4)'s f_o(x) = f_s(x) + margin and
// f_u(x) = min(f_c(x) - margin, fu_fraction f_c(x)) (not below 0), Eq. (1)'s and Kubo's f_hat(x) = f_c(x). Beyond the
// last node the end values hold. In float: the table is read out of line, when the position has moved far enough
// (FrictionTable::window).
#pragma once

#include <array>
#include <cstdint>

namespace firmware::control {

struct FrictionTableParams {
  static constexpr int kMaxCells = 64;
  static constexpr int kMaxNodes = kMaxCells + 1;
  bool enabled = false;
  std::int32_t start_counts = 0;    // node 0's position
  std::int32_t cell_counts = 1000;  // the nodes' spacing, in [1, 1e8]
  std::int32_t cells = 0;           // in [1, kMaxCells] when enabled: nodes 0..cells are used
  float margin_N = 2.0F;            // f_o(x) = f_s(x) + margin, f_u(x) <= f_c(x) - margin; in [0, 1e6]
  // f_u(x) = min(f_c(x) - margin, fu_fraction * f_c(x)), in [0, 1]: f_u is the braking left to the PD while u opposes
  // the motion (Table 1's UC cells), and less of it overshoots less (the identification's margin_u, 0.5).
  float fu_fraction = 0.5F;
  // Per node, magnitudes in N, in [0, 1e6]: the break-away force and the Coulomb friction of +x and of -x.
  std::array<float, kMaxNodes> fs_pos_N{};
  std::array<float, kMaxNodes> fs_neg_N{};
  std::array<float, kMaxNodes> fc_pos_N{};
  std::array<float, kMaxNodes> fc_neg_N{};
};

// The table's four values at a position.
struct FrictionAt {
  float fs_pos_N = 0.0F;
  float fs_neg_N = 0.0F;
  float fc_pos_N = 0.0F;
  float fc_neg_N = 0.0F;
};

// Valid: every field in its range, start + cells * cell inside the 32-bit count range, every used node's value finite
// and in [0, 1e6]. A disabled table is not checked (it can be written node by node, then enabled).
bool friction_table_valid(const FrictionTableParams& t) noexcept;

// Linear interpolation between the nodes around position_counts; the end node's values beyond the ends.
FrictionAt friction_at(const FrictionTableParams& t, std::int32_t position_counts) noexcept;

// The mean of the table's f_c of a direction (+1 / -1) over the positions between a and b (either order; at a if
// a == b): the table's prediction of what a slide over [a, b] measures (the on-line bound with the table).
float mean_fc(const FrictionTableParams& t, int direction, std::int32_t a, std::int32_t b) noexcept;

// How far the position may move from where the table was last read before it is read again: the interpolated values
// then change by at most tolerance_N (the steepest of the four in the cell at position_counts), and at least 1 count.
std::int32_t table_window_counts(const FrictionTableParams& t, std::int32_t position_counts,
                                 float tolerance_N) noexcept;

}  // namespace firmware::control
