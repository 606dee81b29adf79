//! The extraction's scan: every surfel of a dense or sparse volume as a sorted key, word by word
//! over the rows.

use super::*;

/// The surfel keys of a dense volume, in order: one pass over its voxels, parallel over z
/// layers (the first half of the extraction's progress).
pub(super) fn dense_keys(volume: &Volume) -> Result<Vec<u64>> {
    let progress = Counter::new(2 * volume.dims()[2]);
    let [nx, ny, nz] = volume.dims();
    let data = volume.data();
    let layer = nx * ny;
    let zero_row = vec![0u8; nx];
    let layers: Vec<Vec<u64>> = (0..nz)
        .into_par_iter()
        .map(|k| {
            let mut out = Vec::new();
            // Cancelled: the remaining layers are skipped (the error is returned below).
            if !progress.add(1) {
                return out;
            }
            let row_at = |j: usize, k: usize| &data[nx * (j + ny * k)..nx * (j + ny * k) + nx];
            for j in 0..ny {
                let row = row_at(j, k);
                let ym = if j > 0 { row_at(j - 1, k) } else { &zero_row };
                let yp = if j + 1 < ny {
                    row_at(j + 1, k)
                } else {
                    &zero_row
                };
                let zm = if k > 0 { row_at(j, k - 1) } else { &zero_row };
                let zp = if k + 1 < nz {
                    row_at(j, k + 1)
                } else {
                    &zero_row
                };
                let base = (nx * j + layer * k) as u64;
                let mut i = 0;
                while i < nx {
                    if i + 8 <= nx {
                        let w = word(row, i);
                        if w == 0 {
                            i += 8;
                            continue;
                        }
                        // Eight inside voxels whose 6 neighbours are all inside: no surfel.
                        if w == ONES
                            && i > 0
                            && i + 8 < nx
                            && row[i - 1] != 0
                            && row[i + 8] != 0
                            && word(ym, i) == ONES
                            && word(yp, i) == ONES
                            && word(zm, i) == ONES
                            && word(zp, i) == ONES
                        {
                            i += 8;
                            continue;
                        }
                    }
                    if row[i] != 0 {
                        let key = (base + i as u64) << 3;
                        let outside = [
                            i == 0 || row[i - 1] == 0,
                            i + 1 == nx || row[i + 1] == 0,
                            ym[i] == 0,
                            yp[i] == 0,
                            zm[i] == 0,
                            zp[i] == 0,
                        ];
                        for (code, &o) in outside.iter().enumerate() {
                            if o {
                                out.push(key | code as u64);
                            }
                        }
                    }
                    i += 1;
                }
            }
            out
        })
        .collect();
    crate::context::check()?;
    concatenated_keys(layers)
}

/// The keys of all parts, in order, through the checked allocation; surfel ids must fit in
/// `u32`.
pub(super) fn concatenated_keys(parts: Vec<Vec<u64>>) -> Result<Vec<u64>> {
    let total: usize = parts.iter().map(Vec::len).sum();
    if total >= u32::MAX as usize {
        return Err(Error::TooLarge(format!(
            "{total} surfels exceed the limit of 2^32 − 1"
        )));
    }
    let mut keys = try_with_capacity(total, "the surfel keys")?;
    for part in parts {
        keys.extend_from_slice(&part);
    }
    Ok(keys)
}

/// The surfel keys of a sparse volume, in order: the boundary faces of each occupied brick
/// (16 voxels of a row at once, as bits), then one sort. A full brick among six full
/// neighbours has none.
pub(super) fn sparse_keys(volume: &SparseVolume) -> Result<Vec<u64>> {
    let [nx, ny, _] = volume.dims().map(|d| d as u64);
    let bricks = volume.brick_dims();
    let occupied = volume.occupied_bricks();
    let progress = Counter::new(2 * occupied.len());
    let per_brick: Vec<Vec<u64>> = occupied
        .par_iter()
        .map(|&b| {
            let mut out = Vec::new();
            // Cancelled: the remaining bricks are skipped (the error is returned below).
            if !progress.add(1) {
                return out;
            }
            let [bx, by, bz] = volume.brick_coords(b);
            let inner = (0..3).all(|a| {
                let c = [bx, by, bz][a];
                c > 0 && c + 1 < bricks[a]
            });
            if inner
                && volume.is_full_brick([bx, by, bz])
                && [
                    [bx - 1, by, bz],
                    [bx + 1, by, bz],
                    [bx, by - 1, bz],
                    [bx, by + 1, bz],
                    [bx, by, bz - 1],
                    [bx, by, bz + 1],
                ]
                .iter()
                .all(|&n| volume.is_full_brick(n))
            {
                return out;
            }
            for r in 0..BRICK_ROWS {
                let (y, z) = (
                    (by * BRICK + r % BRICK) as i64,
                    (bz * BRICK + r / BRICK) as i64,
                );
                let row = volume.row_bits(bx, y, z);
                if row == 0 {
                    continue;
                }
                let left = if bx > 0 {
                    volume.row_bits(bx - 1, y, z) >> (BRICK - 1)
                } else {
                    0
                };
                let right = volume.row_bits(bx + 1, y, z) & 1;
                // Bit i of a face mask: voxel i is inside and its neighbour that way is not.
                let faces = [
                    row & !(row << 1 | left),
                    row & !(row >> 1 | right << (BRICK - 1)),
                    row & !volume.row_bits(bx, y - 1, z),
                    row & !volume.row_bits(bx, y + 1, z),
                    row & !volume.row_bits(bx, y, z - 1),
                    row & !volume.row_bits(bx, y, z + 1),
                ];
                let mut any = faces.iter().fold(0, |a, &f| a | f);
                let base = nx * (y as u64 + ny * z as u64) + (bx * BRICK) as u64;
                while any != 0 {
                    let i = any.trailing_zeros();
                    any &= any - 1;
                    let key = (base + u64::from(i)) << 3;
                    for (code, f) in faces.iter().enumerate() {
                        if f >> i & 1 == 1 {
                            out.push(key | code as u64);
                        }
                    }
                }
            }
            out
        })
        .collect();
    crate::context::check()?;
    let mut keys = concatenated_keys(per_brick)?;
    keys.par_sort_unstable();
    Ok(keys)
}

pub(super) const ONES: u64 = 0x0101_0101_0101_0101;

pub(super) fn word(row: &[u8], i: usize) -> u64 {
    let mut b = [0u8; 8];
    b.copy_from_slice(&row[i..i + 8]);
    u64::from_ne_bytes(b)
}
