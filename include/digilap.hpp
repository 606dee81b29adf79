// digilap — header-only C++17 RAII wrapper over the C ABI (digilap.h).
//
// * Owning handle types (move-only, freed by their destructor).
// * Failures throw digilap::Error, carrying the digilap_status and the library's message.
// * Arrays come back as std::vector; inputs are taken as digilap::View<T> (pointer + size,
//   implicitly built from std::vector) — the C ABI checks every length.
// * Thread safety: handles are immutable after construction; const member functions may be
//   called from several threads at once (as in the C ABI).
// * Long calls run in the calling thread's current digilap::Context (see Context::Use), or
//   with the library's defaults when there is none.
#ifndef DIGILAP_HPP
#define DIGILAP_HPP

#include "digilap.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace digilap {

/// A failed call: the C status and the message of digilap_last_error().
class Error : public std::runtime_error {
public:
    Error(digilap_status status, const std::string &message)
        : std::runtime_error(message), status_(status) {}
    /// The C status code.
    digilap_status status() const noexcept { return status_; }

private:
    digilap_status status_;
};

namespace detail {
inline void check(digilap_status status) {
    if (status != DIGILAP_OK) {
        throw Error(status, digilap_last_error());
    }
}

template <class T, void (*Free)(T *)> struct Deleter {
    void operator()(T *p) const noexcept { Free(p); }
};

template <class T, void (*Free)(T *)> using Owned = std::unique_ptr<T, Deleter<T, Free>>;
}  // namespace detail

/// Where calls run: a thread pool of its own (`threads`, 0: one per core; 1: one core), a
/// progress callback and a memory budget in bytes (0: none). Calls made on a thread while a
/// `Context::Use` for it lives there run in it; others use the library's defaults.
///
/// The callback receives `(fraction, stage)` on the calling thread (at the start with 0, about
/// every 40 ms, with 1 on success) and returns false to cancel: the call then throws
/// digilap::Error with DIGILAP_CANCELLED within about 0.1 s of work. An exception thrown by
/// the callback cancels the call too, and the call rethrows it. One call at a time per context.
class Context {
public:
    using Progress = std::function<bool(double fraction, const std::string &stage)>;

    explicit Context(std::size_t threads = 0, Progress progress = {},
                     std::uint64_t memory_budget = 0)
        : state_(new State{std::move(progress), nullptr}) {
        digilap_context_options o;
        detail::check(digilap_context_options_default(&o, sizeof o));
        o.threads = threads;
        o.memory_budget = memory_budget;
        if (state_->progress) {
            o.progress = &Context::trampoline;
            o.progress_user = state_.get();
        }
        digilap_context *p = nullptr;
        detail::check(digilap_context_new(&o, &p));
        handle_.reset(p);
    }

    /// Worker threads of the context's pool.
    std::size_t threads() const {
        std::size_t n = 0;
        detail::check(digilap_context_threads(get(), &n));
        return n;
    }

    /// The message of the last call made with this context ("" if it succeeded).
    std::string last_error() const {
        std::size_t needed = 0;
        digilap_context_last_error(get(), nullptr, 0, &needed);
        std::string text(needed, '\0');
        digilap_context_last_error(get(), &text[0], text.size(), nullptr);
        text.resize(needed > 0 ? needed - 1 : 0);
        return text;
    }

    digilap_context *get() const noexcept { return handle_.get(); }

    /// Makes `context` the calling thread's current one while this object lives (scopes nest).
    class Use {
    public:
        explicit Use(Context &context) : previous_(current()) { current() = &context; }
        ~Use() { current() = previous_; }
        Use(const Use &) = delete;
        Use &operator=(const Use &) = delete;

    private:
        Context *previous_;
    };

    /// The calling thread's current context (nullptr: none).
    static Context *&current() noexcept {
        thread_local Context *context = nullptr;
        return context;
    }

    /// Rethrows (once) an exception the callback threw during the last call.
    void rethrow_callback_exception() {
        if (state_->error) {
            std::exception_ptr e = state_->error;
            state_->error = nullptr;
            std::rethrow_exception(e);
        }
    }

private:
    struct State {
        Progress progress;
        std::exception_ptr error;
    };

    static int trampoline(void *user, double fraction, const char *stage) noexcept {
        State *state = static_cast<State *>(user);
        try {
            return state->progress(fraction, stage) ? 0 : 1;
        } catch (...) {
            if (!state->error) state->error = std::current_exception();
            return 1;
        }
    }

    std::unique_ptr<State> state_;  // a stable address for the C callback's user pointer
    detail::Owned<digilap_context, digilap_context_free> handle_;
};

namespace detail {
/// The current context's C handle (NULL: the library's defaults).
inline digilap_context *context() noexcept {
    Context *c = Context::current();
    return c ? c->get() : nullptr;
}

/// check() for a call made with context(): first rethrows the callback's exception, if any.
inline void check_in(digilap_status status) {
    if (Context *c = Context::current()) c->rethrow_callback_exception();
    check(status);
}
}  // namespace detail

/// A read-only view of contiguous elements (a minimal std::span for C++17).
template <class T> struct View {
    const T *data = nullptr;
    std::size_t size = 0;
    View() = default;
    View(const T *d, std::size_t n) : data(d), size(n) {}
    View(const std::vector<T> &v) : data(v.data()), size(v.size()) {}  // NOLINT: implicit
};

namespace detail {
/// The number of triples in a flat array (x, y, z or i, j, k), refusing a remainder.
template <class T> std::size_t triples(View<T> v, const char *what) {
    if (v.size % 3 != 0) {
        throw Error(DIGILAP_WRONG_LENGTH,
                    std::string(what) + ": length " + std::to_string(v.size) +
                        " is not a multiple of 3");
    }
    return v.size / 3;
}
}  // namespace detail

/// The library version string ("major.minor.patch").
inline std::string version() { return digilap_version(); }

/// A built-in implicit shape from a spec ("sphere", "torus:R=1,r=0.4", "poly:EXPR", …).
class Shape {
public:
    explicit Shape(const std::string &spec) {
        digilap_shape *p = nullptr;
        detail::check(digilap_shape_from_spec(spec.c_str(), &p));
        handle_.reset(p);
    }
    const digilap_shape *get() const noexcept { return handle_.get(); }

private:
    detail::Owned<digilap_shape, digilap_shape_free> handle_;
};

/// Which voxels of an image are inside: non-zero (the default), a threshold interval (DGtal's
/// ]lo, hi] by default) or a set of labels. NaN voxels are never inside.
class Selection {
public:
    /// Non-zero voxels are inside.
    Selection() { detail::check(digilap_selection_default(&c_, sizeof c_)); }
    /// lo < v ≤ hi by default (±infinity for one side); the ends' closedness as given.
    static Selection threshold(double lo, double hi, bool lo_closed = false, bool hi_closed = true) {
        Selection s;
        s.c_.kind = DIGILAP_SELECT_THRESHOLD;
        s.c_.lo = lo;
        s.c_.hi = hi;
        s.c_.lo_closed = lo_closed ? 1 : 0;
        s.c_.hi_closed = hi_closed ? 1 : 0;
        return s;
    }
    /// Voxels whose value is one of `labels`.
    static Selection labels(std::vector<std::int64_t> labels) {
        Selection s;
        s.c_.kind = DIGILAP_SELECT_LABELS;
        s.labels_ = std::move(labels);
        return s;
    }
    /// The C rule (valid while this object lives).
    const digilap_selection *get() const noexcept {
        c_.labels = labels_.empty() ? nullptr : labels_.data();
        c_.label_count = labels_.size();
        return &c_;
    }

private:
    mutable digilap_selection c_{};
    std::vector<std::int64_t> labels_;
};

/// A scalar image: typed voxels with spacing, origin and direction (row-major, column c the
/// direction of index axis c), as the file says.
class Image {
public:
    /// Reads .vol, .nii/.nii.gz/.hdr/.img, .nrrd/.nhdr or .mha/.mhd (by extension).
    static Image read(const std::string &path, bool apply_scaling = false) {
        digilap_image *p = nullptr;
        detail::check_in(digilap_image_read(detail::context(), path.c_str(), apply_scaling ? 1 : 0, &p));
        return Image(p);
    }
    /// An image from `len` voxels of `dtype` at `data` (x fastest; copied).
    static Image from_buffer(digilap_dtype dtype, const void *data, std::size_t len,
                             std::array<std::size_t, 3> dims,
                             std::array<double, 3> spacing = {1.0, 1.0, 1.0},
                             std::array<double, 3> origin = {0.0, 0.0, 0.0},
                             std::array<double, 9> direction = {1, 0, 0, 0, 1, 0, 0, 0, 1}) {
        digilap_image *p = nullptr;
        detail::check(digilap_image_from_buffer(dtype, data, len, dims.data(), spacing.data(),
                                                origin.data(), direction.data(), &p));
        return Image(p);
    }
    std::array<std::size_t, 3> dims() const {
        std::array<std::size_t, 3> d{};
        detail::check(digilap_image_info(get(), d.data(), nullptr, nullptr, nullptr, nullptr));
        return d;
    }
    digilap_dtype dtype() const {
        int t = 0;
        detail::check(digilap_image_info(get(), nullptr, &t, nullptr, nullptr, nullptr));
        return static_cast<digilap_dtype>(t);
    }
    std::array<double, 3> spacing() const {
        std::array<double, 3> v{};
        detail::check(digilap_image_info(get(), nullptr, nullptr, v.data(), nullptr, nullptr));
        return v;
    }
    std::array<double, 3> origin() const {
        std::array<double, 3> v{};
        detail::check(digilap_image_info(get(), nullptr, nullptr, nullptr, v.data(), nullptr));
        return v;
    }
    std::array<double, 9> direction() const {
        std::array<double, 9> v{};
        detail::check(digilap_image_info(get(), nullptr, nullptr, nullptr, nullptr, v.data()));
        return v;
    }
    /// (min, max) of the non-NaN voxels.
    std::array<double, 2> range() const {
        std::array<double, 2> r{};
        detail::check(digilap_image_range(get(), &r[0], &r[1], nullptr));
        return r;
    }
    std::size_t nan_count() const {
        std::size_t n = 0;
        detail::check(digilap_image_range(get(), nullptr, nullptr, &n));
        return n;
    }
    const digilap_image *get() const noexcept { return handle_.get(); }

private:
    explicit Image(digilap_image *p) : handle_(p) {}
    detail::Owned<digilap_image, digilap_image_free> handle_;
};

/// A binary volume with its grid step.
class Volume {
public:
    /// Gauss digitization of a shape at grid step h.
    static Volume from_shape(const Shape &shape, double h) {
        digilap_volume *p = nullptr;
        detail::check_in(digilap_volume_from_shape(detail::context(), shape.get(), h, &p));
        return Volume(p);
    }
    /// Voxelization of a caller's triangle mesh by its generalized winding number (≥ ½ inside;
    /// holes, flipped or duplicated faces allowed): `vertices` x, y, z per vertex, `triangles`
    /// three indices each. Voxel size `h` when > 0, else the longest side over `resolution`
    /// (0: 256).
    static Volume from_mesh(View<double> vertices, View<std::uint32_t> triangles, double h = 0.0,
                            std::size_t resolution = 0) {
        digilap_volume *p = nullptr;
        detail::check_in(digilap_volume_from_mesh(
            detail::context(), vertices.data, detail::triples(vertices, "vertices"),
            triangles.data, detail::triples(triangles, "triangles"), resolution, h, &p));
        return Volume(p);
    }
    /// Gauss digitization of f (inside where f ≤ 0) over [lo, hi] (padded by 2 voxels). f is
    /// called from this thread only; an exception thrown by f aborts with
    /// DIGILAP_CALLBACK_FAILED.
    static Volume from_function(const std::function<double(double, double, double)> &f,
                                std::array<double, 3> lo, std::array<double, 3> hi, double h) {
        digilap_volume *p = nullptr;
        auto *user = const_cast<std::function<double(double, double, double)> *>(&f);
        detail::check(digilap_volume_from_function(&trampoline, user, lo.data(), hi.data(), h, &p));
        return Volume(p);
    }
    /// A volume from nx·ny·nz bytes (x fastest; non-zero = inside).
    static Volume from_mask(View<std::uint8_t> mask, std::size_t nx, std::size_t ny,
                            std::size_t nz, double h) {
        digilap_volume *p = nullptr;
        detail::check(digilap_volume_from_mask(mask.data, mask.size, nx, ny, nz, h, &p));
        return Volume(p);
    }
    /// A volume from nx·ny·nz bytes on a physical grid: voxel (i, j, k) at
    /// origin + D·diag(spacing)·(i, j, k), `direction` D row-major and orthonormal.
    static Volume from_mask(View<std::uint8_t> mask, std::array<std::size_t, 3> dims,
                            std::array<double, 3> spacing,
                            std::array<double, 3> origin = {0.0, 0.0, 0.0},
                            std::array<double, 9> direction = {1, 0, 0, 0, 1, 0, 0, 0, 1}) {
        digilap_volume *p = nullptr;
        detail::check(digilap_volume_from_mask_on_grid(mask.data, mask.size, dims.data(),
                                                       spacing.data(), origin.data(),
                                                       direction.data(), &p));
        return Volume(p);
    }
    /// The voxels of `image` that `selection` keeps, on the image's grid (spacing, origin,
    /// direction); `*selected` receives their count.
    static Volume from_image(const Image &image, const Selection &selection = Selection(),
                             std::size_t *selected = nullptr) {
        digilap_volume *p = nullptr;
        detail::check_in(digilap_volume_from_image(detail::context(), image.get(), selection.get(), &p, selected));
        return Volume(p);
    }
    /// Reads a DGtal .vol file (grid step 1).
    static Volume read_vol(const std::string &path) {
        digilap_volume *p = nullptr;
        detail::check_in(digilap_volume_read_vol(detail::context(), path.c_str(), &p));
        return Volume(p);
    }
    /// Dimensions of the voxel box.
    std::array<std::size_t, 3> dims() const {
        std::array<std::size_t, 3> d{};
        std::size_t inside = 0;
        detail::check(digilap_volume_info(get(), d.data(), &inside));
        return d;
    }
    /// Number of inside voxels.
    std::size_t inside_count() const {
        std::array<std::size_t, 3> d{};
        std::size_t inside = 0;
        detail::check(digilap_volume_info(get(), d.data(), &inside));
        return inside;
    }
    /// The grid's spacing.
    std::array<double, 3> spacing() const {
        std::array<double, 3> v{};
        detail::check(digilap_volume_grid(get(), v.data(), nullptr, nullptr));
        return v;
    }
    /// The world position of lattice point 0.
    std::array<double, 3> origin() const {
        std::array<double, 3> v{};
        detail::check(digilap_volume_grid(get(), nullptr, v.data(), nullptr));
        return v;
    }
    /// The grid's direction, row-major.
    std::array<double, 9> direction() const {
        std::array<double, 9> v{};
        detail::check(digilap_volume_grid(get(), nullptr, nullptr, v.data()));
        return v;
    }
    /// The voxels as bytes (1 inside, 0 outside), x fastest; dims() gives the box.
    std::vector<std::uint8_t> mask() const {
        const auto d = dims();
        std::vector<std::uint8_t> m(d[0] * d[1] * d[2]);
        detail::check(digilap_volume_mask(get(), m.data(), m.size()));
        return m;
    }
    const digilap_volume *get() const noexcept { return handle_.get(); }

private:
    explicit Volume(digilap_volume *p) : handle_(p) {}
    static int trampoline(void *user, const double *point, double *value) {
        try {
            auto &f = *static_cast<std::function<double(double, double, double)> *>(user);
            *value = f(point[0], point[1], point[2]);
            return 0;
        } catch (...) {
            return 1;
        }
    }
    detail::Owned<digilap_volume, digilap_volume_free> handle_;
};

/// A digital surface: the boundary surfels of a volume, in a documented order.
class Surface {
public:
    explicit Surface(const Volume &volume,
                     digilap_adjacency adjacency = DIGILAP_ADJACENCY_INTERIOR) {
        digilap_surface *p = nullptr;
        detail::check_in(digilap_surface_extract(detail::context(), volume.get(), adjacency, &p));
        handle_.reset(p);
    }
    /// The surface of a shape digitized at grid step h by bricks, without a byte per voxel of
    /// the box (boxes beyond the 4 GiB voxel limit): the surfels of `Surface(Volume::from_shape)`.
    static Surface from_shape(const Shape &shape, double h,
                              digilap_adjacency adjacency = DIGILAP_ADJACENCY_INTERIOR) {
        digilap_surface *p = nullptr;
        detail::check_in(
            digilap_surface_from_shape(detail::context(), shape.get(), h, adjacency, &p));
        return Surface(p);
    }
    /// Number of surfels n.
    std::size_t size() const {
        std::size_t n = 0;
        detail::check(digilap_surface_size(get(), &n));
        return n;
    }
    /// The object's length scale ℓ (length units) that the default t and II radius follow.
    double length_scale() const {
        double l = 0.0;
        detail::check(digilap_surface_length_scale(get(), &l));
        return l;
    }
    /// Surfel centroids, 3n values (x, y, z per surfel; world positions).
    std::vector<double> centroids() const {
        std::vector<double> v(3 * size());
        detail::check(digilap_surface_centroids(get(), v.data(), v.size()));
        return v;
    }
    /// Fields on the pointels (the degrees of freedom of the polygonal operator, in
    /// Operator::points() order; `values` holds `fields` fields one after the other) carried
    /// to the surfels, each the mean of its four corners: `fields · size()` values in the same
    /// layout, ready for transfer_to_points.
    std::vector<double> pointel_values_at_surfels(View<double> values,
                                                  std::size_t fields = 1) const {
        std::vector<double> v(fields * size());
        detail::check(digilap_surface_pointel_values_at_surfels(get(), values.data, values.size,
                                                                fields, v.data(), v.size()));
        return v;
    }
    /// Trivial (axis) normals, 3n values (world: the grid's direction applied).
    std::vector<double> trivial_normals() const {
        std::vector<double> v(3 * size());
        detail::check(digilap_surface_trivial_normals(get(), v.data(), v.size()));
        return v;
    }
    /// Local indices in the volume's box of each surfel's inside voxel (`inner`, 3n) and outside
    /// voxel (`outer`, 3n; may be −1 or the dimension, one step outside the box).
    std::pair<std::vector<std::int64_t>, std::vector<std::int64_t>> voxels() const {
        std::vector<std::int64_t> inner(3 * size()), outer(3 * size());
        detail::check(digilap_surface_voxels(get(), inner.data(), outer.data(), inner.size()));
        return {std::move(inner), std::move(outer)};
    }
    /// The 4 neighbours of each surfel, 4n ids.
    std::vector<std::uint32_t> adjacency() const {
        std::vector<std::uint32_t> v(4 * size());
        detail::check(digilap_surface_adjacency(get(), v.data(), v.size()));
        return v;
    }
    /// A copy whose surfels sit at the iso-surface crossings of `image`'s grey levels under the
    /// threshold `selection` (this surface must come from a volume of `image`); its dual mesh
    /// and operators use the crossings.
    Surface at_crossings(const Image &image, const Selection &selection) const {
        digilap_surface *p = nullptr;
        detail::check_in(digilap_surface_at_crossings(detail::context(), get(), image.get(), selection.get(), &p));
        return Surface(p);
    }
    const digilap_surface *get() const noexcept { return handle_.get(); }

private:
    explicit Surface(digilap_surface *p) { handle_.reset(p); }
    detail::Owned<digilap_surface, digilap_surface_free> handle_;
};

/// The dual (marching-cubes) mesh; vertex i is the centroid of surfel i.
class Mesh {
public:
    explicit Mesh(const Surface &surface) {
        digilap_mesh *p = nullptr;
        detail::check_in(digilap_mesh_from_surface(detail::context(), surface.get(), &p));
        handle_.reset(p);
    }
    std::size_t vertex_count() const { return sizes().first; }
    std::size_t triangle_count() const { return sizes().second; }
    /// Vertex positions, 3·vertex_count values.
    std::vector<double> vertices() const {
        std::vector<double> v(3 * vertex_count());
        detail::check(digilap_mesh_vertices(get(), v.data(), v.size()));
        return v;
    }
    /// Triangles, 3·triangle_count vertex ids (counter-clockwise from outside).
    std::vector<std::uint32_t> triangles() const {
        std::vector<std::uint32_t> v(3 * triangle_count());
        detail::check(digilap_mesh_triangles(get(), v.data(), v.size()));
        return v;
    }
    const digilap_mesh *get() const noexcept { return handle_.get(); }

private:
    std::pair<std::size_t, std::size_t> sizes() const {
        std::size_t v = 0, t = 0;
        detail::check(digilap_mesh_size(get(), &v, &t));
        return {v, t};
    }
    detail::Owned<digilap_mesh, digilap_mesh_free> handle_;
};

/// A unit normal per surfel.
class Normals {
public:
    /// Estimates normals; `shape` is required for DIGILAP_NORMALS_EXACT, `radius` is the II
    /// ball radius (≤ 0: DGtal's default).
    static Normals estimate(const Surface &surface, digilap_estimator estimator,
                            double radius = 0.0, const Shape *shape = nullptr) {
        digilap_normals *p = nullptr;
        detail::check_in(digilap_normals_estimate(detail::context(), surface.get(), estimator, radius,
                                               shape ? shape->get() : nullptr, &p));
        return Normals(p);
    }
    /// Normals from `image`'s grey-level gradient (the surface must come from a volume of it).
    static Normals from_image_gradient(const Surface &surface, const Image &image) {
        digilap_normals *p = nullptr;
        detail::check_in(digilap_normals_from_image_gradient(detail::context(), surface.get(), image.get(), &p));
        return Normals(p);
    }
    /// Caller-supplied normals, 3n values.
    static Normals from_array(const Surface &surface, View<double> xyz) {
        digilap_normals *p = nullptr;
        detail::check(digilap_normals_from_array(surface.get(), xyz.data, xyz.size, &p));
        return Normals(p);
    }
    /// Caller-supplied normals at a caller's mesh vertices (3 values per vertex), for the heat
    /// method on an Operator::from_mesh.
    static Normals at_vertices(View<double> xyz) {
        digilap_normals *p = nullptr;
        detail::check(digilap_normals_from_array(nullptr, xyz.data, xyz.size, &p));
        return Normals(p);
    }
    /// The normals, 3n values.
    std::vector<double> values(std::size_t n) const {
        std::vector<double> v(3 * n);
        detail::check(digilap_normals_copy(get(), v.data(), v.size()));
        return v;
    }
    const digilap_normals *get() const noexcept { return handle_.get(); }

private:
    explicit Normals(digilap_normals *p) : handle_(p) {}
    detail::Owned<digilap_normals, digilap_normals_free> handle_;
};

/// Surfel measures μ = area·|n·n_trivial| (area = h² on an isotropic grid).
class Measures {
public:
    Measures(const Surface &surface, const Normals &normals) {
        digilap_measures *p = nullptr;
        detail::check_in(digilap_measures_new(detail::context(), surface.get(), normals.get(), &p));
        handle_.reset(p);
    }
    /// μ per surfel (area units).
    std::vector<double> values(std::size_t n) const {
        std::vector<double> v(n);
        detail::check(digilap_measures_copy(get(), v.data(), v.size()));
        return v;
    }
    const digilap_measures *get() const noexcept { return handle_.get(); }

private:
    detail::Owned<digilap_measures, digilap_measures_free> handle_;
};

/// Operator parameters, initialised to the library defaults (heat, paper t, fast, ε = 1e-9).
struct OperatorParams : digilap_operator_params {
    OperatorParams() : digilap_operator_params() {
        detail::check(digilap_operator_params_default(this, sizeof(digilap_operator_params)));
    }
    explicit OperatorParams(digilap_operator_kind k) : OperatorParams() { kind = k; }
};

/// A sparse matrix in CSR form.
struct Csr {
    std::vector<std::size_t> row_ptr;
    std::vector<std::uint32_t> cols;
    std::vector<double> vals;
};

/// A Laplace–Beltrami operator (sign Δ = div ∇, L·1 = 0).
class Operator {
public:
    Operator(const Surface &surface, const OperatorParams &params, const Mesh *mesh = nullptr,
             const Measures *measures = nullptr, const Shape *shape = nullptr) {
        digilap_operator *p = nullptr;
        detail::check_in(digilap_operator_new(detail::context(), surface.get(), mesh ? mesh->get() : nullptr,
                                           measures ? measures->get() : nullptr,
                                           shape ? shape->get() : nullptr, &params, &p));
        handle_.reset(p);
    }
    /// An operator on a caller's own triangle mesh (cotan — manifold meshes only —, mesh,
    /// heat, heat-extrapolated by params.kind); vertex i is the caller's vertex i.
    static Operator from_mesh(View<double> vertices, View<std::uint32_t> triangles,
                              const OperatorParams &params) {
        digilap_operator *p = nullptr;
        detail::check_in(digilap_operator_from_mesh(
            detail::context(), vertices.data, detail::triples(vertices, "vertices"),
            triangles.data, detail::triples(triangles, "triangles"), &params, &p));
        return Operator(p);
    }
    /// Size n.
    std::size_t size() const {
        std::size_t n = 0;
        detail::check(digilap_operator_size(get(), &n));
        return n;
    }
    /// The kernel time t (length²) of a heat or heat-extrapolated operator (throws for the
    /// other kinds).
    double time() const {
        double t = 0.0;
        detail::check(digilap_operator_time(get(), &t));
        return t;
    }
    /// The positions (x, y, z per point, length units) of the degrees of freedom when they are
    /// not the surfels (polygonal: the pointels); empty when entry i is surfel i.
    std::vector<double> points() const {
        std::size_t count = 0;
        detail::check(digilap_operator_points(get(), nullptr, 0, &count));
        std::vector<double> xyz(3 * count);
        if (count > 0) detail::check(digilap_operator_points(get(), xyz.data(), xyz.size(), &count));
        return xyz;
    }
    /// The weights w (M = diag(w)).
    std::vector<double> weights() const {
        std::vector<double> w(size());
        detail::check(digilap_operator_weights(get(), w.data(), w.size()));
        return w;
    }
    /// L·u.
    std::vector<double> apply(View<double> u) const {
        std::vector<double> out(size());
        detail::check_in(digilap_operator_apply(detail::context(), get(), u.data, u.size, out.data(), out.size()));
        return out;
    }
    /// L·u for `count` vectors stored one after the other in `u` (`u.size == count·n`), in one
    /// block application (the kernel operators' lattice passes share their work across it);
    /// each result equals its single `apply`.
    std::vector<double> apply_block(View<double> u, std::size_t count) const {
        std::vector<double> out(u.size);
        detail::check_in(digilap_operator_apply_block(detail::context(), get(), count, u.data, u.size, out.data(),
                                                      out.size()));
        return out;
    }
    /// The matrix (kernel operators: entries with kernel factor ≥ drop_tolerance).
    Csr csr(double drop_tolerance = 0.0) const {
        std::size_t nnz = 0;
        detail::check_in(
            digilap_operator_csr(detail::context(), get(), drop_tolerance, &nnz, nullptr, 0, nullptr, nullptr, 0));
        Csr m;
        m.row_ptr.resize(size() + 1);
        m.cols.resize(nnz);
        m.vals.resize(nnz);
        detail::check_in(digilap_operator_csr(detail::context(), get(), drop_tolerance, &nnz, m.row_ptr.data(), m.row_ptr.size(),
                                           m.cols.data(), m.vals.data(), nnz));
        return m;
    }
    /// One implicit step (I − τL) g = g0 by CG.
    std::vector<double> diffusion_step(View<double> g0, double tau, double tolerance = 1e-10,
                                       std::size_t max_iterations = 10000,
                                       std::size_t *iterations = nullptr) const {
        std::vector<double> g(size());
        detail::check_in(digilap_diffusion_step(detail::context(), get(), g0.data, g0.size, tau, tolerance,
                                             max_iterations, g.data(), g.size(), iterations));
        return g;
    }
    /// Heat-method geodesic distance from surfel ids (heat operators only; tau ≤ 0: t).
    std::vector<double> geodesic(const Normals &normals, View<std::uint32_t> sources,
                                 double tau = 0.0) const {
        std::vector<double> d(size());
        detail::check_in(digilap_geodesic_distance(detail::context(), get(), normals.get(), sources.data,
                                                sources.size, tau, d.data(), d.size()));
        return d;
    }
    const digilap_operator *get() const noexcept { return handle_.get(); }

private:
    explicit Operator(digilap_operator *p) { handle_.reset(p); }
    detail::Owned<digilap_operator, digilap_operator_free> handle_;
};

/// Per-surfel fields carried to arbitrary points (x, y, z each; e.g. the input mesh's
/// vertices): `values` holds `fields` fields of surface.size() values one after the other;
/// the result holds them at the points in the same layout. Gaussian transfer of width `width`
/// (≤ 0: h/√2) weighted by `measures` (nullptr: face areas).
inline std::vector<double> transfer_to_points(const Surface &surface, const Measures *measures,
                                              View<double> points, View<double> values,
                                              std::size_t fields = 1, double width = 0.0) {
    std::size_t count = detail::triples(points, "points");
    if (values.size != fields * surface.size()) {
        throw Error(DIGILAP_WRONG_LENGTH, "values: length " + std::to_string(values.size) +
                                              ", fields × surfels = " +
                                              std::to_string(fields * surface.size()));
    }
    std::vector<double> out(fields * count);
    detail::check_in(digilap_transfer_to_points(detail::context(), surface.get(),
                                                measures ? measures->get() : nullptr,
                                                points.data, count, width, values.data, fields,
                                                out.data(), out.size()));
    return out;
}

/// Fields given at arbitrary points (x, y, z each; e.g. a caller's mesh vertices) carried to
/// the surface's surfels: `values` holds `fields` fields of points.size()/3 values one after
/// the other; the result holds them at the surfels in the same layout. Gaussian transfer of
/// width `width` (≤ 0: max(h/√2, √2·rms distance from a surfel to its nearest point)).
inline std::vector<double> transfer_to_surface(const Surface &surface, View<double> points,
                                               View<double> values, std::size_t fields = 1,
                                               double width = 0.0) {
    std::size_t count = detail::triples(points, "points");
    if (values.size != fields * count) {
        throw Error(DIGILAP_WRONG_LENGTH, "values: length " + std::to_string(values.size) +
                                              ", fields × points = " +
                                              std::to_string(fields * count));
    }
    std::vector<double> out(fields * surface.size());
    detail::check_in(digilap_transfer_to_surface(detail::context(), surface.get(), points.data,
                                                 count, width, values.data, fields, out.data(),
                                                 out.size()));
    return out;
}

/// The surfel nearest to each point (x, y, z each).
inline std::vector<std::uint32_t> nearest_surfels(const Surface &surface, View<double> points) {
    std::size_t count = detail::triples(points, "points");
    std::vector<std::uint32_t> ids(count);
    detail::check_in(digilap_surface_nearest(detail::context(), surface.get(), points.data, count,
                                             ids.data(), ids.size()));
    return ids;
}

/// Eigenpairs of (−M·L) x = λ M x: increasing λ ≥ 0, M-orthonormal vectors.
class Eigenpairs {
public:
    Eigenpairs(const Operator &op, std::size_t k, bool dense = false, double tolerance = 1e-10) {
        digilap_eigenpairs *p = nullptr;
        detail::check_in(digilap_eigenpairs_compute(detail::context(), op.get(), k, dense ? 1 : 0, tolerance, &p));
        handle_.reset(p);
        detail::check(digilap_eigenpairs_info(handle_.get(), &k_, &n_, &residual_max_));
    }
    std::size_t size() const noexcept { return k_; }
    std::size_t dimension() const noexcept { return n_; }
    /// max ‖L x + λ x‖_M.
    double residual_max() const noexcept { return residual_max_; }
    std::vector<double> values() const {
        std::vector<double> v(k_);
        detail::check(digilap_eigenpairs_values(handle_.get(), v.data(), v.size()));
        return v;
    }
    std::vector<double> vector(std::size_t i) const {
        std::vector<double> v(n_);
        detail::check(digilap_eigenpairs_vector(handle_.get(), i, v.data(), v.size()));
        return v;
    }

private:
    detail::Owned<digilap_eigenpairs, digilap_eigenpairs_free> handle_;
    std::size_t k_ = 0, n_ = 0;
    double residual_max_ = 0.0;
};

}  // namespace digilap

#endif  // DIGILAP_HPP
