// digilap's MeshLab filter plugin: the glue between CMeshO and digilap_mesh_filters.h.
#include "filter_digilap.h"

#include "digilap_mesh_filters.h"

#include <digilap.hpp>

#include <vcg/complex/algorithms/update/color.h>

#include <QFile>
#include <QTextStream>

#include <cmath>
#include <exception>
#include <stdexcept>
#include <vector>

using namespace digilap_meshlab;

namespace {

/// The live vertices of a CMeshO as a TriangleMesh (deleted vertices and faces skipped), with
/// the CMeshO vertex of each TriangleMesh vertex.
struct Extracted {
    TriangleMesh mesh;
    std::vector<CVertexO *> vertices;
};

Extracted extract(CMeshO &cm) {
    Extracted e;
    std::vector<std::uint32_t> index(cm.vert.size(), UINT32_MAX);
    for (std::size_t i = 0; i < cm.vert.size(); ++i) {
        CVertexO &v = cm.vert[i];
        if (v.IsD()) continue;
        index[i] = static_cast<std::uint32_t>(e.vertices.size());
        e.vertices.push_back(&v);
        for (int a = 0; a < 3; ++a) e.mesh.xyz.push_back(static_cast<double>(v.P()[a]));
    }
    for (CFaceO &f : cm.face) {
        if (f.IsD()) continue;
        for (int k = 0; k < 3; ++k) {
            e.mesh.triangles.push_back(index[vcg::tri::Index(cm, f.V(k))]);
        }
    }
    return e;
}

/// Area-weighted vertex normals of the extracted mesh (for the heat method on the mesh).
std::vector<double> vertex_normals(const TriangleMesh &m) {
    std::vector<double> n(m.xyz.size(), 0.0);
    for (std::size_t f = 0; f + 2 < m.triangles.size(); f += 3) {
        const double *p[3];
        for (int k = 0; k < 3; ++k) p[k] = &m.xyz[3 * m.triangles[f + k]];
        double u[3], w[3];
        for (int a = 0; a < 3; ++a) {
            u[a] = p[1][a] - p[0][a];
            w[a] = p[2][a] - p[0][a];
        }
        double c[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2],
                       u[0] * w[1] - u[1] * w[0]};
        for (int k = 0; k < 3; ++k) {
            for (int a = 0; a < 3; ++a) n[3 * m.triangles[f + k] + a] += c[a];
        }
    }
    for (std::size_t v = 0; v < n.size(); v += 3) {
        double len = std::sqrt(n[v] * n[v] + n[v + 1] * n[v + 1] + n[v + 2] * n[v + 2]);
        if (len > 0) {
            for (int a = 0; a < 3; ++a) n[v + a] /= len;
        } else {
            n[v + 2] = 1.0;  // an isolated vertex: any unit vector (it gets no heat)
        }
    }
    return n;
}

Settings settings_of(const RichParameterList &par) {
    Settings s;
    s.domain = par.getEnum("domain") == 1 ? Domain::Mesh : Domain::Voxels;
    s.resolution = par.getInt("resolution");
    int choice = par.getEnum("operator");
    const auto &choices = operator_choices();
    if (choice < 0 || choice >= static_cast<int>(choices.size())) {
        throw std::invalid_argument("unknown operator choice");
    }
    s.kind = choices[choice].kind;
    s.time = par.getFloat("kernelTime");
    s.normal_radius = par.getFloat("normalRadius");
    int threads = par.getInt("threads");
    if (threads < 0 || threads > 4096) throw std::invalid_argument("threads: 0 … 4096");
    s.threads = static_cast<std::size_t>(threads);
    return s;
}

/// Writes `fields` fields of per-vertex values at full precision (17 significant digits), one
/// line per vertex, tab-separated: the double values behind MeshLab's float quality.
void save_values(const QString &path, const Result &r) {
    QFile file(path);
    if (!file.open(QIODevice::WriteOnly | QIODevice::Truncate | QIODevice::Text)) {
        throw std::runtime_error("cannot write " + path.toStdString());
    }
    QTextStream out(&file);
    out.setRealNumberPrecision(17);
    out.setRealNumberNotation(QTextStream::SmartNotation);
    std::size_t n = r.fields ? r.values.size() / r.fields : 0;
    for (std::size_t v = 0; v < n; ++v) {
        for (std::size_t f = 0; f < r.fields; ++f) {
            if (f) out << '\t';
            out << r.values[f * n + v];
        }
        out << '\n';
    }
    if (out.status() != QTextStream::Ok) throw std::runtime_error("cannot write " + path.toStdString());
}

/// Per-vertex float attribute `name` (created or reused) set from `values`.
void set_attribute(CMeshO &cm, const Extracted &e, const std::string &name,
                   const std::vector<double> &values) {
    auto h = vcg::tri::Allocator<CMeshO>::FindPerVertexAttribute<float>(cm, name);
    if (!vcg::tri::Allocator<CMeshO>::IsValidHandle<float>(cm, h)) {
        if (vcg::tri::HasPerVertexAttribute(cm, name)) {
            throw std::runtime_error("vertex attribute " + name + " exists with another type");
        }
        h = vcg::tri::Allocator<CMeshO>::AddPerVertexAttribute<float>(cm, name);
    }
    for (std::size_t i = 0; i < e.vertices.size(); ++i) h[e.vertices[i]] = float(values[i]);
}

}  // namespace

FilterDigilap::FilterDigilap() {
    typeList << FP_DIGILAP_EIGENFUNCTIONS << FP_DIGILAP_HEAT_DIFFUSION << FP_DIGILAP_GEODESIC
             << FP_DIGILAP_LAPLACIAN;
    for (FilterIDType tt : types()) actionList << new QAction(filterName(tt), this);
}

FilterDigilap::~FilterDigilap() {
    for (QAction *a : actionList) delete a;
}

QString FilterDigilap::pluginName() const { return "FilterDigilap"; }

QString FilterDigilap::filterName(FilterIDType filter) const {
    switch (filter) {
    case FP_DIGILAP_EIGENFUNCTIONS: return "Digital heat Laplacian eigenfunctions";
    case FP_DIGILAP_HEAT_DIFFUSION: return "Heat diffusion from selected vertices";
    case FP_DIGILAP_GEODESIC: return "Geodesic distance from selected vertices";
    case FP_DIGILAP_LAPLACIAN: return "Laplacian of a vertex attribute";
    default: return "Unknown digilap filter";
    }
}

QString FilterDigilap::filterInfo(FilterIDType filter) const {
    QString common =
        "<br><br>By default the mesh is voxelized (generalized winding number: holes, flipped "
        "or duplicated faces and self-intersections are fine) at the given resolution, the "
        "operator is built on the digital surface of the voxels (integral-invariant normals, "
        "digilap's scale-aware kernel time) and the values are carried back to the mesh's own "
        "vertices by a bias-corrected Gaussian average. <i>On the mesh itself</i> builds a mesh "
        "operator on the current mesh instead (cotan needs an oriented manifold).<br>"
        "digilap " + QString(digilap_version()) +
        ": <i>Caissard, Coeurjolly, Lachaud, Roussillon</i>, <b>\"Laplace–Beltrami Operator on "
        "Digital Surfaces\"</b>, JMIV 2019.";
    switch (filter) {
    case FP_DIGILAP_EIGENFUNCTIONS:
        return "The first eigenfunctions of the Laplace–Beltrami operator (−L x = λ M x, "
               "M-orthonormal), stored as per-vertex float attributes <i>digilap_mode_0</i> … "
               "<i>digilap_mode_{k−1}</i>; the chosen mode is also the vertex quality. The "
               "eigenvalues (length<sup>−2</sup>) are written to the log." + common;
    case FP_DIGILAP_HEAT_DIFFUSION:
        return "One implicit heat-diffusion step (I − τL) g = g<sub>0</sub> from a unit amount "
               "of heat shared by the selected vertices, as vertex quality (heat per unit "
               "area; τ ≤ 0: the kernel time t)." + common;
    case FP_DIGILAP_GEODESIC:
        return "Geodesic distance from the selected vertices by the heat method on digilap's "
               "heat operator (mesh units), as vertex quality; within a few √t of a source the "
               "distance is smoothed (about 1.29·√t at the source itself)." +
               common;
    case FP_DIGILAP_LAPLACIAN:
        return "The Laplace–Beltrami operator (sign Δ = div ∇) applied to the vertex quality "
               "or to a coordinate, as vertex quality (units of the input per length²)." +
               common;
    default: return "";
    }
}

MeshFilterInterface::FilterClass FilterDigilap::getClass(QAction *) {
    return FilterClass(MeshFilterInterface::Quality + MeshFilterInterface::VertexColoring);
}

MeshFilterInterface::FILTER_ARITY FilterDigilap::filterArity(QAction *) const {
    return SINGLE_MESH;
}

int FilterDigilap::getPreConditions(QAction *action) const {
    return ID(action) == FP_DIGILAP_LAPLACIAN ? MeshModel::MM_NONE : MeshModel::MM_FACENUMBER;
}

int FilterDigilap::postCondition(QAction *) const {
    return MeshModel::MM_VERTQUALITY + MeshModel::MM_VERTCOLOR;
}

void FilterDigilap::initParameterSet(QAction *action, MeshModel &, RichParameterList &par) {
    QStringList operators;
    for (const OperatorChoice &c : operator_choices()) operators << c.label;
    switch (ID(action)) {
    case FP_DIGILAP_EIGENFUNCTIONS:
        par.addParam(RichInt("modes", 8, "Modes", "How many eigenfunctions (1 … 200)."));
        par.addParam(RichInt("qualityMode", 1, "Mode shown as quality",
                             "Which eigenfunction becomes the vertex quality (0: the constant)."));
        break;
    case FP_DIGILAP_HEAT_DIFFUSION:
        par.addParam(RichFloat("diffusionTime", 0.0f, "Diffusion time τ",
                               "In squared mesh units; ≤ 0: the operator's kernel time t."));
        break;
    case FP_DIGILAP_LAPLACIAN:
        par.addParam(RichEnum("attribute", 0,
                              QStringList() << "vertex quality" << "x" << "y" << "z",
                              "Attribute", "What the Laplacian is applied to."));
        break;
    default: break;
    }
    par.addParam(RichEnum("domain", 0, QStringList() << "voxelized surface" << "the mesh itself",
                          "Operator on",
                          "The digital surface of the mesh's voxelization (any mesh), or the "
                          "mesh itself (heat, heat-extrapolated, cotan, Belkin)."));
    par.addParam(RichInt("resolution", 128, "Voxels along the longest side",
                         "Voxelization resolution (8 … 1024): the bounding box's longest "
                         "side over this many voxels."));
    // Spectra default to the operator measured most accurate for them (docs/results.md);
    // diffusion, geodesics and the Laplacian to the paper's heat operator.
    int default_operator = 0;
    if (ID(action) == FP_DIGILAP_EIGENFUNCTIONS) {
        for (std::size_t i = 0; i < operator_choices().size(); ++i) {
            if (operator_choices()[i].kind == DIGILAP_OP_POLYGONAL) {
                default_operator = static_cast<int>(i);
            }
        }
    }
    par.addParam(RichEnum("operator", default_operator, operators, "Operator",
                          "digilap's operator kind; the geodesic needs a heat operator, "
                          "polygonal (the default for eigenfunctions) gives eigenfunctions "
                          "only."));
    par.addParam(RichFloat("kernelTime", 0.0f, "Kernel time t",
                           "Heat kernel time in squared mesh units; ≤ 0: digilap's "
                           "scale-aware default 0.1·ℓ²·(h/ℓ)^(1/3)."));
    par.addParam(RichFloat("normalRadius", 0.0f, "Normal estimation radius",
                           "Integral-invariant ball radius in mesh units (voxelized surface); "
                           "≤ 0: digilap's default."));
    par.addParam(RichInt("threads", 0, "Threads", "Worker threads (0: one per core)."));
    par.addParam(RichString("valuesFile", "", "Save full-precision values to",
                            "Optional text file: one line per vertex with the double-precision "
                            "values (MeshLab keeps quality in single precision)."));
}

bool FilterDigilap::fail(const QString &message) {
    errorMessage = "digilap: " + message;
    Log(GLLogStream::SYSTEM, "%s", qUtf8Printable(errorMessage));
    return false;
}

bool FilterDigilap::applyFilter(QAction *action, MeshDocument &md, const RichParameterList &par,
                                vcg::CallBackPos *cb) {
    // Nothing may escape into MeshLab: every failure becomes a message and `false`.
    try {
        MeshModel *mm = md.mm();
        if (mm == nullptr) return fail("there is no current mesh");
        CMeshO &cm = mm->cm;
        Settings settings = settings_of(par);
        Extracted e = extract(cm);
        Progress progress = [cb](double fraction, const std::string &stage) {
            if (cb) cb(int(100.0 * fraction), stage.c_str());
            return true;  // MeshLab 2020.09 has no way to cancel a running filter
        };
        std::vector<std::uint32_t> selected;
        for (std::size_t i = 0; i < e.vertices.size(); ++i) {
            if (e.vertices[i]->IsS()) selected.push_back(static_cast<std::uint32_t>(i));
        }
        Result r;
        int show = 0;
        std::string name = "digilap";
        switch (ID(action)) {
        case FP_DIGILAP_EIGENFUNCTIONS: {
            int modes = par.getInt("modes");
            show = par.getInt("qualityMode");
            if (modes < 1) return fail("the number of modes must be at least 1");
            if (show < 0 || show >= modes) {
                return fail(QString("the mode shown as quality must be between 0 and %1").arg(modes - 1));
            }
            r = eigenfunctions(e.mesh, settings, static_cast<std::size_t>(modes), progress);
            break;
        }
        case FP_DIGILAP_HEAT_DIFFUSION:
            r = heat_diffusion(e.mesh, settings, selected, par.getFloat("diffusionTime"), progress);
            name = "digilap_heat";
            break;
        case FP_DIGILAP_GEODESIC:
            r = geodesic_distance(e.mesh, settings, selected,
                                  settings.domain == Domain::Mesh ? vertex_normals(e.mesh)
                                                                  : std::vector<double>(),
                                  progress);
            name = "digilap_geodesic";
            break;
        case FP_DIGILAP_LAPLACIAN: {
            Attribute attribute = static_cast<Attribute>(par.getEnum("attribute"));
            std::vector<double> quality;
            if (attribute == Attribute::Quality) {
                if (!mm->hasDataMask(MeshModel::MM_VERTQUALITY)) {
                    return fail("the mesh has no vertex quality to take the Laplacian of");
                }
                for (CVertexO *v : e.vertices) quality.push_back(double(v->Q()));
            }
            r = laplacian(e.mesh, settings, attribute, quality, progress);
            name = "digilap_laplacian";
            break;
        }
        default: return fail("unknown filter");
        }
        // Results: every field as a named float attribute, one of them as quality.
        mm->updateDataMask(MeshModel::MM_VERTQUALITY | MeshModel::MM_VERTCOLOR);
        if (ID(action) == FP_DIGILAP_EIGENFUNCTIONS) {
            for (std::size_t f = 0; f < r.fields; ++f) {
                set_attribute(cm, e, "digilap_mode_" + std::to_string(f), r.field(f));
            }
        } else {
            set_attribute(cm, e, name, r.field(0));
        }
        std::vector<double> shown = r.field(static_cast<std::size_t>(show));
        for (std::size_t i = 0; i < e.vertices.size(); ++i) e.vertices[i]->Q() = float(shown[i]);
        vcg::tri::UpdateColor<CMeshO>::PerVertexQualityRamp(cm);
        QString values_file = par.getString("valuesFile");
        if (!values_file.isEmpty()) save_values(values_file, r);

        if (r.surfels) {
            Log("digilap: %zu surfels, voxel size %.6g", r.surfels, r.voxel_size);
        }
        if (r.kernel_time > 0) Log("digilap: kernel time t = %.6g", r.kernel_time);
        for (std::size_t i = 0; i < r.eigenvalues.size(); ++i) {
            Log("digilap: eigenvalue %zu = %.17g", i, r.eigenvalues[i]);
        }
        return true;
    } catch (const digilap::Error &err) {
        return fail(err.what());
    } catch (const std::exception &err) {
        return fail(err.what());
    } catch (...) {
        return fail("an unknown error");
    }
}

MESHLAB_PLUGIN_NAME_EXPORTER(FilterDigilap)
