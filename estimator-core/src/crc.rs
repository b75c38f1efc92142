//! CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320, as zlib and PNG), for the weight blob.

const POLY: u32 = 0xEDB8_8320;

/// The 256-entry table (1 KiB of flash), built at compile time.
const TABLE: [u32; 256] = build_table();

// Evaluated at compile time only: an out-of-range index would fail the build, not panic.
#[allow(clippy::indexing_slicing)]
const fn build_table() -> [u32; 256] {
    let mut table = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 == 1 { (c >> 1) ^ POLY } else { c >> 1 };
            k += 1;
        }
        table[i] = c;
        i += 1;
    }
    table
}

/// CRC-32 of `bytes` (initial value and final xor 0xFFFFFFFF).
pub fn crc32(bytes: &[u8]) -> u32 {
    let mut c = !0u32;
    for b in bytes {
        let idx = ((c ^ u32::from(*b)) & 0xff) as usize;
        c = (c >> 8) ^ TABLE.get(idx).copied().unwrap_or(0);
    }
    !c
}

#[cfg(test)]
mod tests {
    #[test]
    fn matches_the_standard_check_value() {
        assert_eq!(super::crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(super::crc32(b""), 0);
    }
}
