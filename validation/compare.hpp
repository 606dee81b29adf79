// Shared by the validation programs: digilap's cotan matrix (CSR and weights from the C ABI)
// against a CGAL or OpenMesh reference, entry by entry, and the summary they print.
#pragma once

#include "digilap.hpp"
#include "reference.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <vector>

namespace digilap_validation {

inline constexpr double kTolerance = 1e-12;

struct Comparison {
    // max |a − b| / |b| over entries ≥ 1e-4 of their row's scale. Smaller entries are sums of
    // cotangents that nearly cancel (cot α + cot β ≈ 0: slivers of marching-cubes meshes), whose
    // relative error is rounding over cancellation; they are held to `row` like every entry.
    double entry = 0.0;
    double row = 0.0;    // max |a − b| / |L_ii|: every entry, relative to its row's scale
    double area = 0.0;   // max |a − b| / |b| over vertex areas
    double entry_size = 0.0;  // |b| / |L_ii| of the entry where `entry` is reached
};

// digilap's L (CSR from the C ABI) against a reference stiffness W and areas A:
// L_ij = W_ij / A_i, L_ii = −Σ_j W_ij / A_i.
inline Comparison compare(const digilap::Csr &l, const std::vector<double> &weights,
                   const digilap_validation::CotanMatrix &matrix) {
    struct {
        std::vector<std::size_t> row_ptr;
        std::vector<std::uint32_t> cols;
        std::vector<double> vals, areas;
    } ref{matrix.row_ptr(), matrix.cols(), matrix.vals(), matrix.areas()};
    Comparison c;
    const std::size_t n = weights.size();
    for (std::size_t i = 0; i < n; ++i) {
        c.area = std::max(c.area, std::abs(weights[i] - ref.areas[i]) / ref.areas[i]);
        std::map<std::uint32_t, double> expected;
        double diagonal = 0.0;
        for (std::size_t k = ref.row_ptr[i]; k < ref.row_ptr[i + 1]; ++k) {
            expected[ref.cols[k]] += ref.vals[k] / ref.areas[i];
            diagonal -= ref.vals[k];
        }
        expected[static_cast<std::uint32_t>(i)] += diagonal / ref.areas[i];
        std::map<std::uint32_t, double> got;
        for (std::size_t k = l.row_ptr[i]; k < l.row_ptr[i + 1]; ++k) got[l.cols[k]] += l.vals[k];
        const double scale = std::abs(expected[static_cast<std::uint32_t>(i)]);
        for (const auto &[j, b] : expected) {
            const double a = got.count(j) ? got[j] : 0.0;
            c.row = std::max(c.row, std::abs(a - b) / scale);
            if (std::abs(b) > 1e-4 * scale && std::abs(a - b) / std::abs(b) > c.entry) {
                c.entry = std::abs(a - b) / std::abs(b);
                c.entry_size = std::abs(b) / scale;
            }
        }
        for (const auto &[j, a] : got) {
            if (!expected.count(j)) c.row = std::max(c.row, std::abs(a) / scale);
        }
    }
    return c;
}

inline bool report(const char *what, const Comparison &c) {
    const bool ok = c.entry <= kTolerance && c.row <= kTolerance && c.area <= kTolerance;
    std::printf("  %-28s entries %.2e (at an entry %.1e of its row's scale)  rows %.2e  areas "
                "%.2e  %s\n",
                what, c.entry, c.entry_size, c.row, c.area, ok ? "ok" : "FAIL");
    return ok;
}

inline double mean(const std::vector<double> &v) {
    double s = 0.0;
    for (double x : v) s += x;
    return s / static_cast<double>(v.size());
}

// Mean |a − b| over the mean of b.
inline double mean_relative_difference(const std::vector<double> &a, const std::vector<double> &b) {
    double s = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) s += std::abs(a[i] - b[i]);
    return s / (static_cast<double>(a.size()) * mean(b));
}

}  // namespace digilap_validation
