//! Laplace–Beltrami operators: properties, independent re-implementations, ground truth.

mod kernel_operators;
mod mesh_operators;
mod properties;

pub use digilap::expr::Expr;
pub use digilap::ground_truth::GroundTruth;
pub use digilap::operators::{
    apply_to_vec, build_operator, Combinatorial, Cotan, KernelEvaluation, KernelOperator,
    KernelTime, LaplaceOperator, OperatorInputs, OperatorKind, OperatorOptions, VertexArea,
};
pub use digilap::shape::{ImplicitShape, Sphere};
pub use digilap::{
    digitize, parse_shape, Adjacency, DigitalSurface, DualMesh, IntegralInvariant, NormalField,
    SurfelMeasures, Volume,
};

pub fn surface(shape: &dyn ImplicitShape, h: f64) -> DigitalSurface {
    DigitalSurface::extract(
        digitize(shape, &digilap::Digitization::step(h)).unwrap(),
        Adjacency::Interior,
    )
    .unwrap()
}

pub fn exact_measures(s: &DigitalSurface, shape: &dyn ImplicitShape) -> SurfelMeasures {
    SurfelMeasures::new(s, &NormalField::exact(s, shape)).unwrap()
}

pub fn all_operators(
    s: &DigitalSurface,
    shape: &dyn ImplicitShape,
    mu: &SurfelMeasures,
) -> Vec<Box<dyn LaplaceOperator>> {
    let mesh = DualMesh::from_surface(s).unwrap();
    let normals = NormalField::exact(s, shape);
    let inputs = OperatorInputs {
        surface: s,
        mesh: Some(&mesh),
        measures: Some(mu),
        shape: Some(shape),
        normals: Some(&normals),
    };
    OperatorKind::ALL
        .iter()
        .map(|&k| build_operator(k, &inputs, &OperatorOptions::default()).unwrap())
        .collect()
}
