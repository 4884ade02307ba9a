//! Morphology on runs: dilation and erosion by a disk ([`dilate_disk`], [`erode_disk`]).

use crate::{Region, Shape, cspace_obstacle};

/// Dilation of `region` by the disk of radius `radius_cells` ([`Shape::disk`]: offsets whose
/// centre distance is `<= r`), clipped to the grid. Computed as a C-space obstacle with the
/// (symmetric) disk. Non-finite or negative radii give the region unchanged.
///
/// ```
/// use handey_scanline::{dilate_disk, Region};
/// let dot = Region::rect(9, 9, 4, 4, 5, 5);
/// assert_eq!(dilate_disk(&dot, 1.0).area(), 5);
/// assert_eq!(dilate_disk(&dot, 2.0).area(), 13);
/// ```
pub fn dilate_disk(region: &Region, radius_cells: f64) -> Region {
    cspace_obstacle(region, &Shape::disk(radius_cells)).0
}

/// Erosion of `region` by the disk of radius `radius_cells`: the cells `p` such that every cell
/// of the disk placed at `p` is in `region`. Cells **outside the grid count as out**, so cells
/// within the radius of the border are never in the result (the paper's "inscribed circle inside
/// the features" test). Computed on runs as the complement of the dilation of the complement,
/// minus the border band. Non-finite or negative radii give the region unchanged.
///
/// ```
/// use handey_scanline::{erode_disk, Region};
/// let block = Region::rect(10, 10, 2, 2, 7, 7); // 5 x 5
/// assert_eq!(erode_disk(&block, 1.0).area(), 9);
/// assert_eq!(erode_disk(&block, 2.0).area(), 1);
/// // Outside counts as out: the full grid loses its border.
/// assert_eq!(erode_disk(&Region::full(10, 10), 1.0).area(), 64);
/// ```
pub fn erode_disk(region: &Region, radius_cells: f64) -> Region {
    let disk = Shape::disk(radius_cells);
    let k = disk.bbox().map_or(0, |(_, hi)| i64::from(hi.0));
    let (w, h) = (region.width(), region.height());
    let hit_outside = cspace_obstacle(&region.complement(), &disk).0;
    let inner = Region::rect(w, h, k, k, i64::from(w) - k, i64::from(h) - k);
    inner.difference(&hit_outside)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn erosion_of_empty_and_zero_radius() {
        assert!(erode_disk(&Region::empty(4, 4), 1.0).is_empty());
        let r = Region::rect(6, 6, 1, 1, 4, 3);
        assert_eq!(erode_disk(&r, 0.0), r);
        assert_eq!(dilate_disk(&r, 0.0), r);
        assert_eq!(erode_disk(&r, f64::NAN), r);
        assert!(erode_disk(&Region::full(6, 6), 10.0).is_empty());
        assert!(dilate_disk(&r, 100.0).is_full());
    }
}
