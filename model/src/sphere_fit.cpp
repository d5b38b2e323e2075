// The sphere cover of a mesh (the algorithm is described in mesh.hpp).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <queue>

#include "natmo/model/arm_model.hpp"
#include "natmo/model/mesh.hpp"

namespace natmo {
namespace {

// Points bucketed in a uniform grid, for radius and nearest queries.
class PointGrid {
 public:
  PointGrid(const std::vector<Eigen::Vector3d>& points, double cell)
      : points_(points), cell_(cell) {
    lower_ = points[0];
    Eigen::Vector3d upper = points[0];
    for (const Eigen::Vector3d& p : points) {
      lower_ = lower_.cwiseMin(p);
      upper = upper.cwiseMax(p);
    }
    for (int a = 0; a < 3; ++a) {
      dims_[a] = std::max(
          1, static_cast<int>(std::floor((upper[a] - lower_[a]) / cell_)) + 1);
    }
    start_.assign(static_cast<std::size_t>(dims_[0]) * dims_[1] * dims_[2] + 1,
                  0);
    for (const Eigen::Vector3d& p : points) ++start_[index(cell_of(p)) + 1];
    for (std::size_t i = 1; i < start_.size(); ++i) start_[i] += start_[i - 1];
    items_.resize(points.size());
    std::vector<int> fill(start_.begin(), start_.end() - 1);
    for (int i = 0; i < static_cast<int>(points.size()); ++i)
      items_[fill[index(cell_of(points[i]))]++] = i;
  }

  // visit(point index) for every point within `radius` of p.
  template <class Visit>
  void for_each_within(const Eigen::Vector3d& p, double radius,
                       Visit&& visit) const {
    const Eigen::Vector3i lo = cell_of(p - Eigen::Vector3d::Constant(radius));
    const Eigen::Vector3i hi = cell_of(p + Eigen::Vector3d::Constant(radius));
    const double r2 = radius * radius;
    for (int x = lo.x(); x <= hi.x(); ++x) {
      for (int y = lo.y(); y <= hi.y(); ++y) {
        for (int z = lo.z(); z <= hi.z(); ++z) {
          const std::size_t c = index({x, y, z});
          for (int k = start_[c]; k < start_[c + 1]; ++k) {
            const int i = items_[k];
            if ((points_[i] - p).squaredNorm() <= r2) visit(i);
          }
        }
      }
    }
  }

  // How many of the points within `radius` of p are not yet covered, with
  // `uncovered` the per-cell counts: cells wholly inside the ball add their
  // count, cells wholly outside are skipped, the rest are walked.
  int count_uncovered(const Eigen::Vector3d& p, double radius,
                      const std::vector<unsigned char>& covered,
                      const std::vector<int>& uncovered) const {
    const Eigen::Vector3i lo = cell_of(p - Eigen::Vector3d::Constant(radius));
    const Eigen::Vector3i hi = cell_of(p + Eigen::Vector3d::Constant(radius));
    const double r2 = radius * radius;
    int n = 0;
    for (int x = lo.x(); x <= hi.x(); ++x) {
      for (int y = lo.y(); y <= hi.y(); ++y) {
        for (int z = lo.z(); z <= hi.z(); ++z) {
          const std::size_t c = index({x, y, z});
          if (uncovered[c] == 0) continue;
          const Eigen::Vector3d low = lower_ + cell_ * Eigen::Vector3d(x, y, z);
          const Eigen::Vector3d high = low + Eigen::Vector3d::Constant(cell_);
          const Eigen::Vector3d gap =
              (low - p).cwiseMax(p - high).cwiseMax(0.0);
          if (gap.squaredNorm() > r2) continue;
          const Eigen::Vector3d far =
              (p - low).cwiseAbs().cwiseMax((high - p).cwiseAbs());
          if (far.squaredNorm() <= r2) {
            n += uncovered[c];
            continue;
          }
          for (int k = start_[c]; k < start_[c + 1]; ++k) {
            const int i = items_[k];
            if (!covered[i] && (points_[i] - p).squaredNorm() <= r2) ++n;
          }
        }
      }
    }
    return n;
  }
  // The cell of point i (an index into per-cell counts) and the counts of
  // points per cell.
  std::size_t cell_index(int i) const { return index(cell_of(points_[i])); }
  std::vector<int> cell_counts() const {
    std::vector<int> counts(start_.size() - 1);
    for (std::size_t c = 0; c + 1 < start_.size(); ++c)
      counts[c] = start_[c + 1] - start_[c];
    return counts;
  }

  // Distance from p to the nearest point: rings of cells outwards until the
  // next ring cannot hold a nearer one.
  double nearest_distance(const Eigen::Vector3d& p) const {
    const Eigen::Vector3i home = cell_of(p);
    double best2 = std::numeric_limits<double>::infinity();
    const int max_ring = std::max({dims_[0], dims_[1], dims_[2]});
    for (int ring = 0; ring <= max_ring; ++ring) {
      for (int x = home.x() - ring; x <= home.x() + ring; ++x) {
        if (x < 0 || x >= dims_[0]) continue;
        for (int y = home.y() - ring; y <= home.y() + ring; ++y) {
          if (y < 0 || y >= dims_[1]) continue;
          const bool on_shell_xy =
              std::abs(x - home.x()) == ring || std::abs(y - home.y()) == ring;
          for (int z = home.z() - ring; z <= home.z() + ring; ++z) {
            if (z < 0 || z >= dims_[2]) continue;
            if (!on_shell_xy && std::abs(z - home.z()) != ring) continue;
            const std::size_t c = index({x, y, z});
            for (int k = start_[c]; k < start_[c + 1]; ++k)
              best2 = std::min(best2, (points_[items_[k]] - p).squaredNorm());
          }
        }
      }
      // A point in a cell of the next ring is at least ring * cell away.
      if (best2 <= (ring * cell_) * (ring * cell_)) break;
    }
    return std::sqrt(best2);
  }

 private:
  Eigen::Vector3i cell_of(const Eigen::Vector3d& p) const {
    Eigen::Vector3i c;
    for (int a = 0; a < 3; ++a) {
      c[a] =
          std::clamp(static_cast<int>(std::floor((p[a] - lower_[a]) / cell_)),
                     0, dims_[a] - 1);
    }
    return c;
  }
  std::size_t index(const Eigen::Vector3i& c) const {
    return (static_cast<std::size_t>(c.x()) * dims_[1] + c.y()) * dims_[2] +
           c.z();
  }

  const std::vector<Eigen::Vector3d>& points_;
  double cell_;
  Eigen::Vector3d lower_;
  int dims_[3] = {1, 1, 1};
  std::vector<int> start_, items_;
};

// Every vertex, and the subdivision points of triangles longer than
// sqrt(3) spacing, so that every surface point is within `spacing` of one.
std::vector<Eigen::Vector3d> surface_samples(const TriangleMesh& mesh,
                                             double spacing) {
  std::vector<Eigen::Vector3d> samples = mesh.vertices;
  const double edge = std::sqrt(3.0) * spacing;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d& a = mesh.vertices[t[0]];
    const Eigen::Vector3d& b = mesh.vertices[t[1]];
    const Eigen::Vector3d& c = mesh.vertices[t[2]];
    const double longest =
        std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
    const int n = static_cast<int>(std::ceil(longest / edge));
    if (n <= 1) continue;
    for (int i = 0; i <= n; ++i) {
      for (int j = 0; i + j <= n; ++j) {
        const bool corner = (i == 0 && j == 0) || i == n || j == n;
        if (corner) continue;
        samples.push_back(a + (double(i) / n) * (b - a) +
                          (double(j) / n) * (c - a));
      }
    }
  }
  return samples;
}

// Voxel centres inside the mesh: along each axis, the crossings of the
// mesh by the line through each column of centres; a centre is inside for
// that axis when an odd number of crossings lie below it. Inside when two of
// the three axes say so (robust to a small hole or a grazing line).
std::vector<Eigen::Vector3d> inside_centers(const TriangleMesh& mesh,
                                            const Eigen::Vector3d& lower,
                                            double h, const int dims[3]) {
  const std::size_t total =
      static_cast<std::size_t>(dims[0]) * dims[1] * dims[2];
  std::vector<unsigned char> votes(total, 0);
  auto center = [&](int a, int i) { return lower[a] + (i + 0.5) * h; };
  for (int axis = 0; axis < 3; ++axis) {
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    // A small fixed offset keeps the lines off edges and vertices that lie
    // exactly on grid coordinates (the test meshes' corners do).
    const double du = 1.3e-5 * h, dv = 2.9e-5 * h;
    std::vector<std::vector<double>> crossings(
        static_cast<std::size_t>(dims[u]) * dims[v]);
    for (const Eigen::Vector3i& t : mesh.triangles) {
      const Eigen::Vector3d& a = mesh.vertices[t[0]];
      const Eigen::Vector3d& b = mesh.vertices[t[1]];
      const Eigen::Vector3d& c = mesh.vertices[t[2]];
      const double umin = std::min({a[u], b[u], c[u]});
      const double umax = std::max({a[u], b[u], c[u]});
      const double vmin = std::min({a[v], b[v], c[v]});
      const double vmax = std::max({a[v], b[v], c[v]});
      const int i0 =
          std::max(0, int(std::ceil((umin - du - lower[u]) / h - 0.5)));
      const int i1 = std::min(
          dims[u] - 1, int(std::floor((umax - du - lower[u]) / h - 0.5)));
      const int j0 =
          std::max(0, int(std::ceil((vmin - dv - lower[v]) / h - 0.5)));
      const int j1 = std::min(
          dims[v] - 1, int(std::floor((vmax - dv - lower[v]) / h - 0.5)));
      if (i0 > i1 || j0 > j1) continue;
      const double area =
          (b[u] - a[u]) * (c[v] - a[v]) - (c[u] - a[u]) * (b[v] - a[v]);
      if (area == 0.0) continue;  // edge-on to the lines
      for (int i = i0; i <= i1; ++i) {
        const double pu = center(u, i) + du;
        for (int j = j0; j <= j1; ++j) {
          const double pv = center(v, j) + dv;
          // Barycentric coordinates of the line's foot in the projection.
          const double wa =
              ((b[u] - pu) * (c[v] - pv) - (c[u] - pu) * (b[v] - pv)) / area;
          const double wb =
              ((c[u] - pu) * (a[v] - pv) - (a[u] - pu) * (c[v] - pv)) / area;
          const double wc = 1.0 - wa - wb;
          if (wa < 0.0 || wb < 0.0 || wc < 0.0) continue;
          crossings[static_cast<std::size_t>(i) * dims[v] + j].push_back(
              wa * a[axis] + wb * b[axis] + wc * c[axis]);
        }
      }
    }
    for (int i = 0; i < dims[u]; ++i) {
      for (int j = 0; j < dims[v]; ++j) {
        std::vector<double>& line =
            crossings[static_cast<std::size_t>(i) * dims[v] + j];
        if (line.empty()) continue;
        std::sort(line.begin(), line.end());
        std::size_t below = 0;
        for (int k = 0; k < dims[axis]; ++k) {
          const double x = center(axis, k);
          while (below < line.size() && line[below] < x) ++below;
          if (below % 2 == 0) continue;
          int cell[3];
          cell[axis] = k;
          cell[u] = i;
          cell[v] = j;
          ++votes[(static_cast<std::size_t>(cell[0]) * dims[1] + cell[1]) *
                      dims[2] +
                  cell[2]];
        }
      }
    }
  }
  std::vector<Eigen::Vector3d> centers;
  for (int x = 0; x < dims[0]; ++x) {
    for (int y = 0; y < dims[1]; ++y) {
      for (int z = 0; z < dims[2]; ++z) {
        if (votes[(static_cast<std::size_t>(x) * dims[1] + y) * dims[2] + z] >=
            2)
          centers.emplace_back(center(0, x), center(1, y), center(2, z));
      }
    }
  }
  return centers;
}

struct Candidate {
  Eigen::Vector3d center;
  double radius;
};

// One greedy cover at `tolerance`; empty when it needs more than `budget`.
std::vector<FittedSphere> cover(const TriangleMesh& mesh, double tolerance,
                                int budget, int* sample_count) {
  const double spacing = 0.25 * tolerance;
  const std::vector<Eigen::Vector3d> samples = surface_samples(mesh, spacing);
  *sample_count = static_cast<int>(samples.size());
  Eigen::Vector3d lower = samples[0], upper = samples[0];
  for (const Eigen::Vector3d& p : samples) {
    lower = lower.cwiseMin(p);
    upper = upper.cwiseMax(p);
  }
  const Eigen::Vector3d extent = upper - lower;
  const double longest = std::max(extent.maxCoeff(), 1e-9);
  const double h = longest / 32.0;
  int dims[3];
  for (int a = 0; a < 3; ++a)
    dims[a] = std::max(1, static_cast<int>(std::ceil(extent[a] / h)));
  // Centre the voxel grid on the box.
  Eigen::Vector3d grid_lower = lower;
  for (int a = 0; a < 3; ++a) grid_lower[a] -= 0.5 * (dims[a] * h - extent[a]);

  const PointGrid grid(samples, std::max(tolerance, longest / 48.0));
  std::vector<Candidate> candidates;
  for (const Eigen::Vector3d& c : inside_centers(mesh, grid_lower, h, dims)) {
    const double depth = std::max(0.0, grid.nearest_distance(c) - spacing);
    candidates.push_back({c, depth + tolerance});
  }

  std::vector<unsigned char> covered(samples.size(), 0);
  std::vector<int> uncovered = grid.cell_counts();
  auto uncovered_count = [&](const Candidate& c) {
    return grid.count_uncovered(c.center, c.radius, covered, uncovered);
  };
  struct Entry {
    int count;
    double radius;
    int index;
    bool operator<(const Entry& o) const {  // the heap's top is the greatest
      if (count != o.count) return count < o.count;
      if (radius != o.radius) return radius < o.radius;
      return index > o.index;
    }
  };
  std::vector<FittedSphere> chosen;
  std::size_t left = samples.size();
  // Lazy greedy over candidates[first, end): counts only fall, so a fresh
  // count still at the top of the heap is the best. False past the budget.
  auto greedy = [&](std::size_t first) {
    std::priority_queue<Entry> heap;
    for (std::size_t i = first; i < candidates.size(); ++i) {
      const int count = uncovered_count(candidates[i]);
      if (count > 0)
        heap.push({count, candidates[i].radius, static_cast<int>(i)});
    }
    while (left > 0 && !heap.empty()) {
      Entry top = heap.top();
      heap.pop();
      top.count = uncovered_count(candidates[top.index]);
      if (top.count == 0) continue;
      if (!heap.empty() && top < heap.top()) {
        heap.push(top);
        continue;
      }
      if (static_cast<int>(chosen.size()) == budget) return false;
      const Candidate& c = candidates[top.index];
      chosen.push_back({c.center, c.radius});
      grid.for_each_within(c.center, c.radius, [&](int i) {
        if (!covered[i]) {
          covered[i] = 1;
          --uncovered[grid.cell_index(i)];
          --left;
        }
      });
    }
    return true;
  };
  // The inside centres first; then, for what they leave (thin parts), the
  // samples still uncovered as centres of spheres of the tolerance.
  if (!greedy(0)) return {};
  const std::size_t first_sample = candidates.size();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (!covered[i]) candidates.push_back({samples[i], tolerance});
  }
  if (!greedy(first_sample)) return {};
  return chosen;
}

}  // namespace

SphereFit fit_spheres(const TriangleMesh& mesh,
                      const SphereFitOptions& options) {
  if (mesh.triangles.empty() || mesh.vertices.empty())
    throw ModelError("a mesh to fit spheres to has no triangles");
  if (!(options.tolerance > 0.0) || !std::isfinite(options.tolerance)) {
    throw ModelError(fmt::format(
        "the sphere tolerance {} m is not positive; give a length above 0",
        options.tolerance));
  }
  if (options.budget < 1) {
    throw ModelError(fmt::format(
        "the sphere budget {} is below 1; give at least one sphere per mesh",
        options.budget));
  }
  for (const Eigen::Vector3i& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      if (t[k] < 0 || t[k] >= static_cast<int>(mesh.vertices.size())) {
        throw ModelError(
            fmt::format("a mesh triangle names vertex {}, and the mesh has {}",
                        t[k], mesh.vertices.size()));
      }
    }
  }
  for (const Eigen::Vector3d& v : mesh.vertices) {
    if (!v.allFinite()) throw ModelError("a mesh vertex is not finite");
  }
  SphereFit fit;
  fit.tolerance = options.tolerance;
  // Ends: at a tolerance past the mesh's diagonal one sample's sphere
  // covers every sample.
  for (;;) {
    fit.spheres = cover(mesh, fit.tolerance, options.budget, &fit.samples);
    if (!fit.spheres.empty()) return fit;
    fit.tolerance *= 1.5;
  }
}

}  // namespace natmo
