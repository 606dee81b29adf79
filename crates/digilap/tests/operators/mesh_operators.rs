//! The mesh operators: the fast cotan assembly against its reference and an independent
//! implementation, and its Matrix Market export.

use super::*;

/// The row-gathering cotan assembly reproduces the triplet-sort reference bit for bit (both sum
/// each vertex's corners in triangle order; an edge's two halves commute), on meshes with and
/// without obtuse triangles, for both area kinds.
#[test]
fn fast_cotan_assembly_equals_the_reference_exactly() {
    let bunny = format!("{}/../../data/bunny-32.vol", env!("CARGO_MANIFEST_DIR"));
    let surfaces = [
        surface(&Sphere::unit(), 0.07),
        DigitalSurface::extract(Volume::read_vol(bunny).unwrap(), Adjacency::Interior).unwrap(),
    ];
    type Soup = (Vec<[f64; 3]>, Vec<[u32; 3]>);
    let mut meshes: Vec<Soup> = surfaces
        .iter()
        .map(|s| {
            let m = DualMesh::from_surface(s).unwrap();
            (m.positions().to_vec(), m.triangles().to_vec())
        })
        .collect();
    // An open mesh (a spherical cap: border vertices have one more neighbour than triangles),
    // which takes the general path.
    let (p, t) = &meshes[0];
    let cap: Vec<[u32; 3]> = t
        .iter()
        .filter(|t| t.iter().all(|&v| p[v as usize][2] > 0.3))
        .copied()
        .collect();
    let mut index = vec![u32::MAX; p.len()];
    let mut cap_positions = Vec::new();
    for &v in cap.iter().flatten() {
        if index[v as usize] == u32::MAX {
            index[v as usize] = cap_positions.len() as u32;
            cap_positions.push(p[v as usize]);
        }
    }
    let cap = cap.iter().map(|t| t.map(|v| index[v as usize])).collect();
    meshes.push((cap_positions, cap));
    for (m, (positions, triangles)) in meshes.iter().enumerate() {
        for area in [VertexArea::Barycentric, VertexArea::MixedVoronoi] {
            let fast = Cotan::new(positions, triangles, area).unwrap();
            // Closed meshes have exactly 3F entries (the in-place path); the cap has more.
            let closed = m < surfaces.len();
            assert_eq!(fast.stiffness().nnz() == 3 * triangles.len(), closed);
            let reference = Cotan::new_reference(positions, triangles, area).unwrap();
            assert_eq!(fast.stiffness(), reference.stiffness());
            assert_eq!(fast.weights(), reference.weights());
        }
    }
    // A soup with a vertex in no triangle, and one with a repeated vertex, are errors.
    let p = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [5.0, 5.0, 5.0],
    ];
    assert!(Cotan::new(&p, &[[0, 1, 2]], VertexArea::Barycentric).is_err());
    assert!(Cotan::new(&p[..3], &[[0, 1, 1]], VertexArea::Barycentric).is_err());
    assert!(Cotan::new(&p[..3], &[[0, 1, 3]], VertexArea::Barycentric).is_err());
}

/// Cotan weights recomputed independently: angles by acos, edges found by brute force.
#[test]
fn cotan_matches_an_independent_implementation() {
    for spec in ["sphere", "torus:R=1,r=0.4"] {
        let shape = parse_shape(spec).unwrap();
        let s = surface(shape.as_ref(), 0.2);
        let mesh = DualMesh::from_surface(&s).unwrap();
        let cot = Cotan::from_dual_mesh(&mesh, VertexArea::Barycentric).unwrap();
        let csr = cot.to_csr(0.0).unwrap();
        let p = mesh.positions();
        let mut w = std::collections::HashMap::<(u32, u32), f64>::new();
        let mut area = vec![0.0; p.len()];
        for t in mesh.triangles() {
            for k in 0..3 {
                let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
                let u: Vec<f64> = (0..3)
                    .map(|d| p[b as usize][d] - p[a as usize][d])
                    .collect();
                let v: Vec<f64> = (0..3)
                    .map(|d| p[c as usize][d] - p[a as usize][d])
                    .collect();
                let nu = u.iter().map(|x| x * x).sum::<f64>().sqrt();
                let nv = v.iter().map(|x| x * x).sum::<f64>().sqrt();
                let angle = ((u[0] * v[0] + u[1] * v[1] + u[2] * v[2]) / (nu * nv)).acos();
                *w.entry((b.min(c), b.max(c))).or_default() += 0.5 / angle.tan();
                if k == 0 {
                    let ar = 0.5 * nu * nv * angle.sin();
                    for &x in t {
                        area[x as usize] += ar / 3.0;
                    }
                }
            }
        }
        for (&(i, j), &wij) in &w {
            let (i, j) = (i as usize, j as usize);
            assert!(
                (csr.get(i, j) - wij / area[i]).abs() < 1e-12 * (1.0 + csr.get(i, j).abs()),
                "{spec}"
            );
            assert!(
                (csr.get(j, i) - wij / area[j]).abs() < 1e-12 * (1.0 + csr.get(j, i).abs()),
                "{spec}"
            );
        }
        for (i, (a, b)) in cot.weights().iter().zip(&area).enumerate() {
            assert!((a - b).abs() < 1e-14, "{spec}: area {i}");
        }
        // Every off-diagonal entry corresponds to a mesh edge.
        let offdiag: usize = (0..p.len())
            .map(|i| {
                (csr.row_ptr[i]..csr.row_ptr[i + 1])
                    .filter(|&k| csr.cols[k] as usize != i)
                    .count()
            })
            .sum();
        assert_eq!(offdiag, 2 * w.len(), "{spec}");
    }
}

/// The cotan matrix written as Matrix Market with its OFF mesh, read back, checked against an
/// independent cotan computed on the mesh read from the file.
#[test]
fn cotan_matrix_market_matches_the_exported_mesh() {
    let s = surface(&Sphere::unit(), 0.25);
    let mesh = DualMesh::from_surface(&s).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let off = dir.path().join("m.off");
    digilap::mesh_io::write_mesh(
        &off,
        digilap::mesh_io::MeshFormat::Off,
        mesh.positions(),
        mesh.triangles(),
        &Default::default(),
    )
    .unwrap();
    let cot = Cotan::from_dual_mesh(&mesh, VertexArea::Barycentric).unwrap();
    let mut mtx = Vec::new();
    cot.to_csr(0.0)
        .unwrap()
        .write_matrix_market(&mut mtx)
        .unwrap();
    // Read both files back.
    let text = std::fs::read_to_string(&off).unwrap();
    let mut lines = text.lines().skip(1);
    let counts: Vec<usize> = lines
        .next()
        .unwrap()
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    let p: Vec<[f64; 3]> = (0..counts[0])
        .map(|_| {
            let v: Vec<f64> = lines
                .next()
                .unwrap()
                .split_whitespace()
                .map(|x| x.parse().unwrap())
                .collect();
            [v[0], v[1], v[2]]
        })
        .collect();
    let tris: Vec<[usize; 3]> = (0..counts[1])
        .map(|_| {
            let v: Vec<usize> = lines
                .next()
                .unwrap()
                .split_whitespace()
                .skip(1)
                .map(|x| x.parse().unwrap())
                .collect();
            [v[0], v[1], v[2]]
        })
        .collect();
    let mut entries = std::collections::HashMap::<(usize, usize), f64>::new();
    for line in String::from_utf8(mtx)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('%'))
        .skip(1)
    {
        let v: Vec<&str> = line.split_whitespace().collect();
        entries.insert(
            (
                v[0].parse::<usize>().unwrap() - 1,
                v[1].parse::<usize>().unwrap() - 1,
            ),
            v[2].parse().unwrap(),
        );
    }
    // Independent cotan: L_ij = (cot α + cot β) / (2 A_i), A_i = ⅓ incident area.
    let n = p.len();
    let mut area = vec![0.0; n];
    let mut w = std::collections::HashMap::<(usize, usize), f64>::new();
    for t in &tris {
        let e = |a: usize, b: usize| [p[b][0] - p[a][0], p[b][1] - p[a][1], p[b][2] - p[a][2]];
        let (u, v) = (e(t[0], t[1]), e(t[0], t[2]));
        let cr = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        let a = 0.5 * (cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]).sqrt();
        for k in 0..3 {
            area[t[k]] += a / 3.0;
            let (o, i, j) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
            let (x, y) = (e(o, i), e(o, j));
            let dot = x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
            let cot = dot / (2.0 * a);
            *w.entry((i, j)).or_default() += cot;
            *w.entry((j, i)).or_default() += cot;
        }
    }
    let mut checked = 0;
    for (&(i, j), &wij) in &w {
        let want = wij / (2.0 * area[i]);
        let got = entries[&(i, j)];
        assert!(
            (got - want).abs() <= 1e-12 * want.abs().max(1.0),
            "({i}, {j}): {got} vs {want}"
        );
        checked += 1;
    }
    for i in 0..n {
        let row: f64 = w
            .iter()
            .filter(|((a, _), _)| *a == i)
            .map(|(_, v)| v)
            .sum::<f64>()
            / (2.0 * area[i]);
        assert!(
            (entries[&(i, i)] + row).abs() <= 1e-12 * row.abs(),
            "diagonal {i}"
        );
    }
    assert_eq!(entries.len(), checked + n);
}
