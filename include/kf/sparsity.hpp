// SPDX-License-Identifier: MIT
// kf::sparsity<R, C>: which entries of a matrix may be nonzero, known at compile time. A process
// model's Jacobian F is very often the identity plus a few blocks (an INS: position from
// velocity, velocity from attitude and the accelerometer bias, attitude from the gyro bias), so
// most of the 2 N³ multiply-adds of F P Fᵀ are products with zeros. A model that declares F's
// pattern as a static member lets kf::ekf form F P Fᵀ + Q from the nonzeros alone:
//
//   struct ins {
//     static constexpr auto F_sparsity =
//         kf::sparsity<13, 13>::identity().with({{pN, vN}, {pE, vE}, {pD, vD}})
//             .with_block(vN, phi, 3, 3);
//     ...
//   };
//
// The pattern is a promise about every F the model returns, analytic or differentiated: an entry
// outside it must be exactly zero. kf::ekf checks the promise in every predict (the entries
// outside it summed, a vectorised pass) and refuses a step that breaks it with
// status::outside_declared_sparsity, the filter unchanged. A model may declare Q's pattern too
// (`Q_sparsity`; a diagonal Q is `kf::sparsity<N, N>::identity()`): kf::ekf and kf::ukf then
// test Q's symmetry on the pattern's pairs alone, after checking its other entries zero. Dense
// stays the default: without the members nothing changes. docs/writing-a-model.md, "Declaring
// F's structure".
#pragma once

#include <array>
#include <cstddef>
#include <initializer_list>
#include <utility>

namespace kf {

/// The entries of a Rows × Cols matrix that may be nonzero (all others are exact zeros).
/// A literal type: a model declares one as `static constexpr`, and it can be a template argument.
template <int Rows, int Cols>
struct sparsity {
  static_assert(Rows > 0 && Cols > 0, "kf::sparsity needs a positive size");
  static constexpr int rows = Rows;  ///< the matrix's rows
  static constexpr int cols = Cols;  ///< the matrix's columns

  /// nonzero[r][c]: entry (r, c) may be nonzero. Public, so that the type is structural.
  std::array<std::array<bool, Cols>, Rows> nonzero{};

  /// No entry: the zero matrix (start from here, or from identity() or dense()).
  static constexpr sparsity none() { return {}; }

  /// Every entry: a dense matrix.
  static constexpr sparsity dense() {
    sparsity s;
    for (auto& row : s.nonzero) row.fill(true);
    return s;
  }

  /// The diagonal (of a square matrix): F = I + … starts here.
  static constexpr sparsity identity() {
    static_assert(Rows == Cols, "kf::sparsity::identity() is for a square matrix");
    sparsity s;
    for (int i = 0; i < Rows; ++i)
      s.nonzero[static_cast<std::size_t>(i)][static_cast<std::size_t>(i)] = true;
    return s;
  }

  /// This pattern and the entries {row, column} of the list. An index out of range makes the
  /// constant expression that declares the pattern ill-formed (a compile error).
  constexpr sparsity with(std::initializer_list<std::pair<int, int>> entries) const {
    sparsity s = *this;
    for (const auto& [r, c] : entries) s.set(r, c);
    return s;
  }

  /// This pattern and the block of rows × cols entries whose top-left entry is (row, col).
  constexpr sparsity with_block(int row, int col, int block_rows, int block_cols) const {
    sparsity s = *this;
    for (int r = row; r < row + block_rows; ++r)
      for (int c = col; c < col + block_cols; ++c) s.set(r, c);
    return s;
  }

  /// Entry (r, c) may be nonzero.
  constexpr bool at(int r, int c) const {
    return nonzero[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)];
  }

  /// The number of entries that may be nonzero.
  constexpr int count() const {
    int n = 0;
    for (const auto& row : nonzero)
      for (bool b : row) n += b ? 1 : 0;
    return n;
  }

  /// The number of entries of row r that may be nonzero.
  constexpr int count_in_row(int r) const {
    int n = 0;
    for (bool b : nonzero[static_cast<std::size_t>(r)]) n += b ? 1 : 0;
    return n;
  }

  /// Equal patterns.
  friend constexpr bool operator==(const sparsity&, const sparsity&) = default;

 private:
  constexpr void set(int r, int c) {
    // Not a constant expression when out of range: the declaration fails to compile.
    if (r < 0 || r >= Rows || c < 0 || c >= Cols) throw "kf::sparsity: an entry is out of range";
    nonzero[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)] = true;
  }
};

/// True for a kf::sparsity.
template <class T>
inline constexpr bool is_sparsity = false;
/// True for a kf::sparsity (the specialisation for one).
template <int Rows, int Cols>
inline constexpr bool is_sparsity<sparsity<Rows, Cols>> = true;

}  // namespace kf
