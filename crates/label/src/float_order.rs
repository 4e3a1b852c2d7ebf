//! Floats as integer keys in `f64::total_cmp`'s order: one integer comparison per pair, for any floats (NaNs
//! and both zeros included), where the hot loops of the labeller compare or select many of them.

/// A key whose unsigned order is `f64::total_cmp`'s: negative values (negative NaNs first) have every bit
/// flipped, the others only the sign bit set.
#[inline]
pub(crate) fn total_order_key(x: f64) -> u64 {
    let b = x.to_bits();
    if b >> 63 == 1 { !b } else { b | 1 << 63 }
}

/// The float of a [`total_order_key`].
#[inline]
pub(crate) fn from_total_order_key(k: u64) -> f64 {
    f64::from_bits(if k >> 63 == 1 { k & !(1 << 63) } else { !k })
}
