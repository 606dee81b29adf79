//! A structure's voxels as a mask: cropped from the label map, its 6-connected components, the
//! largest kept in its own box with its cavities filled, its surfel count, and the mask as a
//! volume on the image's grid.

use super::{label_index, LabelBox};
use crate::context;
use crate::error::Result;
use crate::image::Image;
use crate::volume::Volume;

/// The structure's voxels in its bounding box grown by one voxel on each side (so that the box's
/// border is outside): the mask, its dims and the image index of its first voxel (may be −1).
pub(super) fn crop(
    image: &Image,
    labels: &[i64],
    mine: &[usize],
    bbox: &LabelBox,
) -> Result<(Vec<u8>, [usize; 3], [i64; 3])> {
    let [nx, ny, _] = image.dims();
    let dims = [0, 1, 2].map(|a| bbox.hi[a] - bbox.lo[a] + 3);
    let first = [0, 1, 2].map(|a| bbox.lo[a] as i64 - 1);
    let mut mask = context::try_zeroed_bytes(dims[0] * dims[1] * dims[2])?;
    let data = image.data();
    for z in bbox.lo[2]..=bbox.hi[2] {
        for y in bbox.lo[1]..=bbox.hi[1] {
            let row = (z * ny + y) * nx;
            let out = ((z + 1 - bbox.lo[2]) * dims[1] + (y + 1 - bbox.lo[1])) * dims[0];
            for x in bbox.lo[0]..=bbox.hi[0] {
                if label_index(data.value(row + x), labels).is_some_and(|l| mine.contains(&l)) {
                    mask[out + x + 1 - bbox.lo[0]] = 1;
                }
            }
        }
    }
    Ok((mask, dims, first))
}

/// The mask cropped to the box of its inside voxels grown by one voxel on each side (the
/// border outside again), with its dims and the image index of its first voxel. `O(N)`.
pub(super) fn shrink_to_inside(
    mask: Vec<u8>,
    dims: [usize; 3],
    first: [i64; 3],
) -> Result<(Vec<u8>, [usize; 3], [i64; 3])> {
    let [nx, ny, _] = dims;
    let mut lo = dims;
    let mut hi = [0usize; 3];
    for (v, _) in mask.iter().enumerate().filter(|(_, &m)| m != 0) {
        let p = [v % nx, (v / nx) % ny, v / (nx * ny)];
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    // Empty, or already tight (one outside voxel on each side).
    let empty = lo[0] > hi[0];
    if empty || (0..3).all(|a| lo[a] == 1 && hi[a] + 2 == dims[a]) {
        return Ok((mask, dims, first));
    }
    let lo = lo.map(|l| l - 1);
    let new_dims = [0, 1, 2].map(|a| hi[a] + 2 - lo[a]);
    let mut out = context::try_zeroed_bytes(new_dims[0] * new_dims[1] * new_dims[2])?;
    for z in 0..new_dims[2] {
        for y in 0..new_dims[1] {
            let from = ((z + lo[2]) * ny + y + lo[1]) * nx + lo[0];
            let to = (z * new_dims[1] + y) * new_dims[0];
            out[to..to + new_dims[0]].copy_from_slice(&mask[from..from + new_dims[0]]);
        }
    }
    let new_first = [0, 1, 2].map(|a| first[a] + lo[a] as i64);
    Ok((out, new_dims, new_first))
}

/// Labels the 6-connected components of the inside voxels in place (component `c` gets
/// `c + 1`, capped at 255: components past 254 share 255) and returns each one's surfel count
/// (inside–outside face pairs) and first voxel. `O(N)`.
pub(super) fn label_components(mask: &mut [u8], dims: [usize; 3]) -> Vec<(usize, usize)> {
    let mut components: Vec<(usize, usize)> = Vec::new();
    let mut stack = Vec::new();
    let mut seen = vec![false; mask.len()];
    for start in 0..mask.len() {
        if mask[start] == 0 || seen[start] {
            continue;
        }
        let id = (components.len() + 1).min(255) as u8;
        let mut faces = 0;
        seen[start] = true;
        stack.push(start);
        while let Some(v) = stack.pop() {
            mask[v] = id;
            for w in neighbours6(v, dims) {
                match w {
                    Some(w) if mask[w] != 0 => {
                        if !seen[w] {
                            seen[w] = true;
                            stack.push(w);
                        }
                    }
                    _ => faces += 1,
                }
            }
        }
        components.push((faces, start));
    }
    components
}

/// Keeps only the component with the most surfels (the whole connected set of its first voxel).
pub(super) fn keep_largest(mask: &mut [u8], dims: [usize; 3], components: &[(usize, usize)]) {
    if components.len() < 2 {
        return;
    }
    let &(_, start) = components
        .iter()
        .max_by_key(|(faces, _)| *faces)
        .expect("components");
    let mut keep = vec![false; mask.len()];
    let mut stack = vec![start];
    keep[start] = true;
    while let Some(v) = stack.pop() {
        for w in neighbours6(v, dims).into_iter().flatten() {
            if mask[w] != 0 && !keep[w] {
                keep[w] = true;
                stack.push(w);
            }
        }
    }
    for (m, k) in mask.iter_mut().zip(keep) {
        if !k {
            *m = 0;
        }
    }
}

/// Fills the outside voxels not 18-connected to the box's border (cavities: the outside is
/// 18-connected where the inside is 6-connected), so that one closed surface remains.
pub(super) fn fill_cavities(mask: &mut [u8], dims: [usize; 3]) {
    let [nx, ny, nz] = dims;
    let mut outside = vec![false; mask.len()];
    let mut stack = Vec::new();
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                let border =
                    x == 0 || y == 0 || z == 0 || x + 1 == nx || y + 1 == ny || z + 1 == nz;
                let v = (z * ny + y) * nx + x;
                if border && mask[v] == 0 {
                    outside[v] = true;
                    stack.push(v);
                }
            }
        }
    }
    while let Some(v) = stack.pop() {
        let (x, y, z) = (v % nx, (v / nx) % ny, v / (nx * ny));
        for dz in -1i64..=1 {
            for dy in -1i64..=1 {
                for dx in -1i64..=1 {
                    let off = dx.abs() + dy.abs() + dz.abs();
                    if off == 0 || off == 3 {
                        continue;
                    }
                    let (wx, wy, wz) = (x as i64 + dx, y as i64 + dy, z as i64 + dz);
                    if wx < 0
                        || wy < 0
                        || wz < 0
                        || wx >= nx as i64
                        || wy >= ny as i64
                        || wz >= nz as i64
                    {
                        continue;
                    }
                    let w = (wz as usize * ny + wy as usize) * nx + wx as usize;
                    if mask[w] == 0 && !outside[w] {
                        outside[w] = true;
                        stack.push(w);
                    }
                }
            }
        }
    }
    for (m, o) in mask.iter_mut().zip(outside) {
        if !o && *m == 0 {
            *m = 1;
        }
    }
}

/// Inside–outside face pairs of a binary mask (its surfels).
pub(super) fn face_count(mask: &[u8], dims: [usize; 3]) -> usize {
    (0..mask.len())
        .filter(|&v| mask[v] != 0)
        .map(|v| {
            neighbours6(v, dims)
                .iter()
                .filter(|w| w.is_none_or(|w| mask[w] == 0))
                .count()
        })
        .sum()
}

/// The six face neighbours of voxel `v` (`None` past the box).
fn neighbours6(v: usize, dims: [usize; 3]) -> [Option<usize>; 6] {
    let [nx, ny, nz] = dims;
    let (x, y, z) = (v % nx, (v / nx) % ny, v / (nx * ny));
    [
        (x > 0).then(|| v - 1),
        (x + 1 < nx).then(|| v + 1),
        (y > 0).then(|| v - nx),
        (y + 1 < ny).then(|| v + nx),
        (z > 0).then(|| v - nx * ny),
        (z + 1 < nz).then(|| v + nx * ny),
    ]
}

/// The cropped mask as a volume on the image's grid, placed where the image's voxels are.
pub(super) fn lattice_volume(
    image: &Image,
    dims: [usize; 3],
    first: [i64; 3],
    mask: Vec<u8>,
) -> Result<Volume> {
    let (grid, origin) = image.lattice();
    let origin = [0, 1, 2].map(|a| origin[a] + first[a]);
    Volume::from_binary(dims, origin, grid.h_max(), mask)?.with_grid(grid)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two cubes (3³ at the corner, 4³ far away) in a 20³ box: the larger is kept, its box
    /// is 6³ with one outside voxel around, placed where it was; a cavity inside is filled.
    #[test]
    fn the_largest_component_is_kept_in_its_own_box_with_its_cavities_filled() {
        let dims = [20, 20, 20];
        let at = |x: usize, y: usize, z: usize| (z * 20 + y) * 20 + x;
        let mut mask = vec![0u8; 8000];
        for (lo, side) in [(1, 3), (12, 4)] {
            for z in lo..lo + side {
                for y in lo..lo + side {
                    for x in lo..lo + side {
                        mask[at(x, y, z)] = 1;
                    }
                }
            }
        }
        let components = label_components(&mut mask, dims);
        assert_eq!(components.len(), 2);
        assert_eq!(components[0].0, 6 * 9);
        assert_eq!(components[1].0, 6 * 16);
        keep_largest(&mut mask, dims, &components);
        let (mut small, small_dims, first) = shrink_to_inside(mask, dims, [-1, 5, 7]).unwrap();
        assert_eq!(small_dims, [6, 6, 6]);
        assert_eq!(first, [10, 16, 18]);
        assert_eq!(small.iter().filter(|&&v| v != 0).count(), 64);
        assert_eq!(face_count(&small, small_dims), 6 * 16);
        // A one-voxel cavity at the cube's centre-ish voxel is filled.
        small[(2 * 6 + 2) * 6 + 2] = 0;
        assert_eq!(face_count(&small, small_dims), 6 * 16 + 6);
        fill_cavities(&mut small, small_dims);
        assert_eq!(face_count(&small, small_dims), 6 * 16);
        // A tight box comes back as it is.
        let (again, again_dims, again_first) = shrink_to_inside(small, small_dims, first).unwrap();
        assert_eq!(
            (again.len(), again_dims, again_first),
            (216, [6, 6, 6], first)
        );
    }
}
