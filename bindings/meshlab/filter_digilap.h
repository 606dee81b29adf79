// digilap's MeshLab 2020.09 filter plugin: Laplace–Beltrami operators on the digital surface of
// the current mesh's voxelization (or on the mesh itself), with the results on the mesh's own
// vertices as vertex quality (coloured by MeshLab's quality ramp) and named float attributes.
//
// Filters (MeshLab's "Quality" and "Vertex Coloring" classes):
//   "Digital heat Laplacian eigenfunctions"    k modes as attributes digilap_mode_0 … k−1; the
//                                              chosen one as quality
//   "Heat diffusion from selected vertices"    one implicit heat step from unit total mass
//   "Geodesic distance from selected vertices" digilap's heat method, zero at the sources
//   "Laplacian of a vertex attribute"          L·u of the vertex quality or of x, y or z
// The computations are in digilap_mesh_filters.h; this file only moves data between CMeshO
// and them, reports progress through vcg::CallBackPos and turns every failure into
// `errorMessage` and `return false` (MeshLab's convention), logged as well.
#ifndef FILTER_DIGILAP_H
#define FILTER_DIGILAP_H

#include <QObject>
#include <common/interfaces.h>

class FilterDigilap : public QObject, public MeshFilterInterface {
    Q_OBJECT
    MESHLAB_PLUGIN_IID_EXPORTER(MESH_FILTER_INTERFACE_IID)
    Q_INTERFACES(MeshFilterInterface)

public:
    enum {
        FP_DIGILAP_EIGENFUNCTIONS,
        FP_DIGILAP_HEAT_DIFFUSION,
        FP_DIGILAP_GEODESIC,
        FP_DIGILAP_LAPLACIAN,
    };

    FilterDigilap();
    ~FilterDigilap() override;

    QString pluginName() const override;
    QString filterName(FilterIDType filter) const override;
    QString filterInfo(FilterIDType filter) const override;
    FilterClass getClass(QAction *action) override;
    FILTER_ARITY filterArity(QAction *action) const override;
    int getPreConditions(QAction *action) const override;
    int postCondition(QAction *action) const override;
    void initParameterSet(QAction *action, MeshModel &m, RichParameterList &parlst) override;
    bool applyFilter(QAction *action, MeshDocument &md, const RichParameterList &par,
                     vcg::CallBackPos *cb) override;

private:
    bool fail(const QString &message);
};

#endif
