#include "firmware/control/friction_table.hpp"

#include <cmath>

namespace firmware::control {
namespace {

constexpr float kMaxForce_N = 1e6F;

bool force_ok(float f) noexcept { return std::isfinite(f) && f >= 0.0F && f <= kMaxForce_N; }

// The cell holding position_counts and the fraction across it, clamped to the table's ends.
struct Cell {
  int i = 0;       // node i .. i + 1
  float t = 0.0F;  // 0 at node i, 1 at node i + 1
};
// Inside the span, rel < cells * cell_counts <= 2^32 - 1 (validated: both ends in the 32-bit count range), so the
// division is a 32-bit one: the Cortex-M4 has it in hardware, a 64-bit one is a library call (docs/fixed-point.md).
std::uint32_t cell_index(std::int64_t rel, std::int32_t cell_counts) noexcept {
  return static_cast<std::uint32_t>(rel) / static_cast<std::uint32_t>(cell_counts);
}

Cell cell_of(const FrictionTableParams& t, std::int32_t position_counts) noexcept {
  const std::int64_t rel = static_cast<std::int64_t>(position_counts) - t.start_counts;
  if (rel <= 0) return {0, 0.0F};
  if (rel >= std::int64_t{t.cells} * t.cell_counts) return {t.cells - 1, 1.0F};
  const std::uint32_t i = cell_index(rel, t.cell_counts);
  const auto within = static_cast<std::uint32_t>(rel) - i * static_cast<std::uint32_t>(t.cell_counts);
  return {static_cast<int>(i), static_cast<float>(within) / static_cast<float>(t.cell_counts)};
}

float lerp(const std::array<float, FrictionTableParams::kMaxNodes>& v, Cell c) noexcept {
  const auto i = static_cast<std::size_t>(c.i);
  return (1.0F - c.t) * v[i] + c.t * v[i + 1];  // exact at both nodes (t = 0 and t = 1)
}

}  // namespace

bool friction_table_valid(const FrictionTableParams& t) noexcept {
  if (!t.enabled) return true;
  if (t.cells < 1 || t.cells > FrictionTableParams::kMaxCells) return false;
  if (t.cell_counts < 1 || t.cell_counts > 100'000'000) return false;
  const std::int64_t end = static_cast<std::int64_t>(t.start_counts) + std::int64_t{t.cells} * t.cell_counts;
  if (end > INT32_MAX) return false;
  if (!force_ok(t.margin_N) || !(t.fu_fraction >= 0.0F && t.fu_fraction <= 1.0F)) return false;
  for (int i = 0; i <= t.cells; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (!force_ok(t.fs_pos_N[k]) || !force_ok(t.fs_neg_N[k]) || !force_ok(t.fc_pos_N[k]) || !force_ok(t.fc_neg_N[k]))
      return false;
  }
  return true;
}

FrictionAt friction_at(const FrictionTableParams& t, std::int32_t position_counts) noexcept {
  const Cell c = cell_of(t, position_counts);
  return {lerp(t.fs_pos_N, c), lerp(t.fs_neg_N, c), lerp(t.fc_pos_N, c), lerp(t.fc_neg_N, c)};
}

float mean_fc(const FrictionTableParams& t, int direction, std::int32_t a, std::int32_t b) noexcept {
  const auto& v = direction > 0 ? t.fc_pos_N : t.fc_neg_N;
  if (a > b) {
    const std::int32_t s = a;
    a = b;
    b = s;
  }
  if (a == b) return lerp(v, cell_of(t, a));
  // The integral of the piecewise-linear curve, cell by cell (the part of each cell inside [a, b]: a trapezoid), the
  // flat ends beyond the table included.
  double sum = 0.0;
  std::int64_t x = a;
  while (x < b) {
    const std::int64_t rel = x - t.start_counts;
    std::int64_t next = b;
    if (rel < 0) {
      next = t.start_counts < b ? t.start_counts : b;
    } else if (rel < std::int64_t{t.cells} * t.cell_counts) {
      const std::int64_t edge =
          t.start_counts + (std::int64_t{cell_index(rel, t.cell_counts)} + 1) * std::int64_t{t.cell_counts};
      if (edge < next) next = edge;
    }
    const float f0 = lerp(v, cell_of(t, static_cast<std::int32_t>(x)));
    const float f1 = lerp(v, cell_of(t, static_cast<std::int32_t>(next)));
    sum += 0.5 * (static_cast<double>(f0) + static_cast<double>(f1)) * static_cast<double>(next - x);
    x = next;
  }
  return static_cast<float>(sum / static_cast<double>(std::int64_t{b} - a));
}

std::int32_t table_window_counts(const FrictionTableParams& t, std::int32_t position_counts,
                                 float tolerance_N) noexcept {
  const Cell c = cell_of(t, position_counts);
  const auto i = static_cast<std::size_t>(c.i);
  float steep = 0.0F;
  for (const auto* v : {&t.fs_pos_N, &t.fs_neg_N, &t.fc_pos_N, &t.fc_neg_N}) {
    const float d = std::fabs((*v)[i + 1] - (*v)[i]);
    if (d > steep) steep = d;
  }
  // steep / cell_counts N per count: the window is tolerance / slope, at least 1 count and at most a cell.
  if (steep <= tolerance_N) return t.cell_counts;
  const float w = tolerance_N / steep * static_cast<float>(t.cell_counts);
  return w < 1.0F ? 1 : static_cast<std::int32_t>(w);
}

}  // namespace firmware::control
