//! The binary `.rolls` file: a fixed little-endian header written by hand, a section table,
//! postcard payloads and a CRC-32 over the whole file.
//!
//! ```text
//! offset  size        field
//! 0       8           magic "ROLLSIMG"
//! 8       2           format version (u16, = image::FORMAT_VERSION)
//! 10      2           section count (u16, = 6)
//! 12      4           total file length in bytes, trailer included (u32)
//! 16      16 × count  section table: id u16, flags u16 (0), offset u32, length u32, crc32 u32
//! ...                 section payloads (postcard), contiguous, in table order
//! len-4   4           crc32 (ISO-HDLC, crc32fast) of bytes 0 .. len-4
//! ```
//!
//! Sections, in this order: 1 `meta`, 2 `biases`, 3 `neurons`, 4 `stp`, 5 `ltp`, 6 `io`
//! (sensors, commands, routes, taps). The decoder accepts exactly what the encoder writes: a file
//! is decoded, validated, re-encoded and compared, so bytes → image → bytes is the identity and
//! any other input (truncated, wrong magic, unknown version, a flipped bit, a section of the wrong
//! length, a non-canonical payload) is rejected with one error naming the byte offset. It never
//! panics.

use serde::{Deserialize, Serialize, de::DeserializeOwned};

use crate::image::{
    ChipImage, CommandSpec, FORMAT_VERSION, ImageError, ImageItem, ImageProblem, LatchArray, Route,
    SensorSpec, Tap,
};

/// The 8 magic bytes at offset 0.
pub const MAGIC: [u8; 8] = *b"ROLLSIMG";
/// Bytes of the fixed header before the section table.
pub const HEADER_LEN: usize = 16;
/// Bytes of one section-table entry.
pub const ENTRY_LEN: usize = 16;
/// Bytes of the trailing checksum.
pub const TRAILER_LEN: usize = 4;
/// Section names by id - 1.
pub const SECTIONS: [&str; 6] = ["meta", "biases", "neurons", "stp", "ltp", "io"];

/// The host-side interface part of an image, stored as one section.
#[derive(Serialize, Deserialize)]
struct Io {
    sensors: Vec<SensorSpec>,
    commands: Vec<CommandSpec>,
    routes: Vec<Route>,
    taps: Vec<Tap>,
}

/// Why bytes are not a valid `.rolls` file: one problem at one byte offset.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("byte {offset}: {kind}")]
pub struct BinaryError {
    /// Byte offset of the problem in the file.
    pub offset: usize,
    /// What is wrong.
    pub kind: BinaryErrorKind,
}

/// What is wrong with the bytes of a `.rolls` file (or an AER word stream).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BinaryErrorKind {
    /// A field lies past the end of the file.
    #[error("file truncated")]
    Truncated,
    /// Fewer bytes than the header needs.
    #[error("file truncated: {len} bytes, the header alone has {HEADER_LEN}")]
    ShortHeader {
        /// The length in bytes.
        len: usize,
    },
    /// The first 8 bytes are not `ROLLSIMG`.
    #[error("wrong magic: not a ROLLS image (expected \"ROLLSIMG\")")]
    BadMagic,
    /// A format version this build does not read.
    #[error("unknown format version {0} (this build reads version {FORMAT_VERSION})")]
    UnknownVersion(u16),
    /// Fewer bytes than the header's total length.
    #[error("file truncated: {len} bytes, the header says {declared}")]
    ShorterThanDeclared {
        /// The length in bytes.
        len: usize,
        /// The total length the header declares.
        declared: usize,
    },
    /// Bytes after the header's total length.
    #[error("{0} unexpected bytes after the end of the image")]
    TrailingBytes(usize),
    /// The header's section count is not the format's.
    #[error("section count {found} (expected {expected})")]
    SectionCount {
        /// The count found.
        found: u16,
        /// The count the format has.
        expected: usize,
    },
    /// The section table does not fit before the trailer.
    #[error("file truncated inside the section table")]
    TruncatedTable,
    /// A table entry with the wrong section id.
    #[error("section {index} has id {id}, expected {} ({name})", index + 1)]
    SectionId {
        /// The table entry (0-based).
        index: usize,
        /// The id found in it.
        id: u16,
        /// The section.
        name: &'static str,
    },
    /// A table entry's reserved flags are set.
    #[error("section `{0}`: reserved flags are not 0")]
    ReservedFlags(&'static str),
    /// A section starts outside the space left for it.
    #[error("section `{name}` starts at {offset}, outside {lowest}..={end}")]
    SectionStart {
        /// The section.
        name: &'static str,
        /// Where the section starts.
        offset: usize,
        /// The lowest allowed start.
        lowest: usize,
        /// Where the section ends.
        end: usize,
    },
    /// A section's length does not fill the space up to the next one.
    #[error(
        "section `{name}` has wrong length {len} (it spans bytes {offset}..{end}, {} bytes)",
        end - offset
    )]
    SectionLength {
        /// The section.
        name: &'static str,
        /// The length in bytes.
        len: usize,
        /// Where the section starts.
        offset: usize,
        /// Where the section ends.
        end: usize,
    },
    /// A section's payload does not match its checksum.
    #[error("section `{name}` (bytes {offset}..{end}): checksum mismatch, the file is corrupt")]
    SectionChecksum {
        /// The section.
        name: &'static str,
        /// Where the section starts.
        offset: usize,
        /// Where the section ends.
        end: usize,
    },
    /// The whole-file checksum does not match.
    #[error("file checksum mismatch, the file is corrupt")]
    FileChecksum,
    /// A section's payload decodes with bytes left over.
    #[error("section `{name}`: {extra} unexpected bytes at its end")]
    SectionTrailing {
        /// The section.
        name: &'static str,
        /// How many bytes are left over.
        extra: usize,
    },
    /// A section's payload does not decode.
    #[error("section `{name}`: malformed payload ({detail})")]
    MalformedPayload {
        /// The section.
        name: &'static str,
        /// The decoder's message.
        detail: String,
    },
    /// The decoded image breaks an invariant.
    #[error("section `{name}`: invalid image: {error}")]
    InvalidImage {
        /// The section.
        name: &'static str,
        /// The broken invariant.
        error: ImageError,
    },
    /// The decoded image cannot be encoded again.
    #[error("image does not re-encode: {0}")]
    NotReencodable(String),
    /// The bytes are not the canonical encoding of the image they decode to.
    #[error("non-canonical encoding (the same image encodes differently)")]
    NonCanonical,
    /// An AER byte stream whose length is not a multiple of 4.
    #[error("AER stream of {0} bytes ends inside a word (words are 4 bytes)")]
    PartialWord(usize),
}

fn fail<T>(offset: usize, kind: BinaryErrorKind) -> Result<T, BinaryError> {
    Err(BinaryError { offset, kind })
}

fn payloads(img: &ChipImage) -> Result<Vec<Vec<u8>>, postcard::Error> {
    let io = Io {
        sensors: img.sensors.clone(),
        commands: img.commands.clone(),
        routes: img.routes.clone(),
        taps: img.taps.clone(),
    };
    Ok(vec![
        postcard::to_stdvec(&img.meta)?,
        postcard::to_stdvec(&img.biases)?,
        postcard::to_stdvec(&img.neurons)?,
        postcard::to_stdvec(&img.stp)?,
        postcard::to_stdvec(&img.ltp)?,
        postcard::to_stdvec(&io)?,
    ])
}

/// The `.rolls` bytes of a valid image (the image is validated first).
pub fn encode(img: &ChipImage) -> Result<Vec<u8>, ImageError> {
    img.validate()?;
    encode_unchecked(img)
}

/// The `.rolls` bytes of any image, valid or not, with correct lengths and checksums: how tests
/// build a corrupt file that only the semantic validation can refuse. [`decode`] rejects the
/// bytes of an invalid image.
pub fn encode_unchecked(img: &ChipImage) -> Result<Vec<u8>, ImageError> {
    let parts = payloads(img).map_err(|e| ImageError {
        item: ImageItem::Image,
        problem: ImageProblem::Postcard(e),
    })?;
    let table_end = HEADER_LEN + ENTRY_LEN * parts.len();
    let total = table_end + parts.iter().map(Vec::len).sum::<usize>() + TRAILER_LEN;
    let total32 = u32::try_from(total).map_err(|_| ImageError {
        item: ImageItem::Image,
        problem: ImageProblem::TooLong(total),
    })?;
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    // Six sections, a constant that fits u16.
    out.extend_from_slice(&(parts.len() as u16).to_le_bytes());
    out.extend_from_slice(&total32.to_le_bytes());
    let mut offset = table_end;
    for (i, p) in parts.iter().enumerate() {
        // `offset` and the lengths are below `total`, which fits u32 (checked above).
        out.extend_from_slice(&(i as u16 + 1).to_le_bytes());
        out.extend_from_slice(&0u16.to_le_bytes());
        out.extend_from_slice(&(offset as u32).to_le_bytes());
        out.extend_from_slice(&(p.len() as u32).to_le_bytes());
        out.extend_from_slice(&crc32fast::hash(p).to_le_bytes());
        offset += p.len();
    }
    for p in &parts {
        out.extend_from_slice(p);
    }
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    Ok(out)
}

fn u16_at(b: &[u8], at: usize) -> Option<u16> {
    let s = b.get(at..at + 2)?;
    Some(u16::from_le_bytes([s[0], s[1]]))
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    let s = b.get(at..at + 4)?;
    Some(u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
}

/// Read a little-endian field that the header checks have proven to be in bounds.
fn field32(b: &[u8], at: usize) -> Result<u32, BinaryError> {
    u32_at(b, at).map_or_else(|| fail(b.len(), BinaryErrorKind::Truncated), Ok)
}

fn field16(b: &[u8], at: usize) -> Result<u16, BinaryError> {
    u16_at(b, at).map_or_else(|| fail(b.len(), BinaryErrorKind::Truncated), Ok)
}

/// Check header, table and checksums; return each section's `(offset, bytes)`.
fn sections(b: &[u8]) -> Result<Vec<(usize, &[u8])>, BinaryError> {
    let n = SECTIONS.len();
    let table_end = HEADER_LEN + ENTRY_LEN * n;
    if b.len() < HEADER_LEN {
        return fail(b.len(), BinaryErrorKind::ShortHeader { len: b.len() });
    }
    if let Some(i) = (0..MAGIC.len()).find(|&i| b[i] != MAGIC[i]) {
        return fail(i, BinaryErrorKind::BadMagic);
    }
    let version = field16(b, 8)?;
    if version != FORMAT_VERSION {
        return fail(8, BinaryErrorKind::UnknownVersion(version));
    }
    let declared = field32(b, 12)? as usize;
    if b.len() < declared {
        return fail(
            b.len(),
            BinaryErrorKind::ShorterThanDeclared {
                len: b.len(),
                declared,
            },
        );
    }
    if b.len() > declared {
        return fail(declared, BinaryErrorKind::TrailingBytes(b.len() - declared));
    }
    let found = field16(b, 10)?;
    if usize::from(found) != n {
        return fail(10, BinaryErrorKind::SectionCount { found, expected: n });
    }
    if b.len() < table_end + TRAILER_LEN {
        return fail(b.len(), BinaryErrorKind::TruncatedTable);
    }
    let data_end = b.len() - TRAILER_LEN;
    // Pass 1: ids, flags and where each section starts, all from the table.
    let mut starts = Vec::with_capacity(n);
    for (i, name) in SECTIONS.iter().enumerate() {
        let t = HEADER_LEN + ENTRY_LEN * i;
        let id = field16(b, t)?;
        if usize::from(id) != i + 1 {
            return fail(t, BinaryErrorKind::SectionId { index: i, id, name });
        }
        if field16(b, t + 2)? != 0 {
            return fail(t + 2, BinaryErrorKind::ReservedFlags(name));
        }
        let offset = field32(b, t + 4)? as usize;
        let lowest = starts.last().copied().unwrap_or(table_end);
        let ok = if i == 0 {
            offset == table_end
        } else {
            (lowest..=data_end).contains(&offset)
        };
        if !ok {
            return fail(
                t + 4,
                BinaryErrorKind::SectionStart {
                    name,
                    offset,
                    lowest,
                    end: data_end,
                },
            );
        }
        starts.push(offset);
    }
    // Pass 2: each length must fill the space up to the next section (or the trailer), then
    // each payload must match its checksum.
    let mut out = Vec::with_capacity(n);
    for (i, name) in SECTIONS.iter().enumerate() {
        let t = HEADER_LEN + ENTRY_LEN * i;
        let offset = starts[i];
        let end = starts.get(i + 1).copied().unwrap_or(data_end);
        let len = field32(b, t + 8)? as usize;
        if len != end - offset {
            return fail(
                t + 8,
                BinaryErrorKind::SectionLength {
                    name,
                    len,
                    offset,
                    end,
                },
            );
        }
        let payload = &b[offset..end];
        if crc32fast::hash(payload) != field32(b, t + 12)? {
            return fail(
                offset,
                BinaryErrorKind::SectionChecksum { name, offset, end },
            );
        }
        out.push((offset, payload));
    }
    if crc32fast::hash(&b[..data_end]) != field32(b, data_end)? {
        return fail(data_end, BinaryErrorKind::FileChecksum);
    }
    Ok(out)
}

fn section<T: DeserializeOwned>(
    name: &'static str,
    (offset, bytes): (usize, &[u8]),
) -> Result<T, BinaryError> {
    match postcard::take_from_bytes::<T>(bytes) {
        Ok((v, [])) => Ok(v),
        Ok((_, rest)) => fail(
            offset + bytes.len() - rest.len(),
            BinaryErrorKind::SectionTrailing {
                name,
                extra: rest.len(),
            },
        ),
        Err(e) => fail(
            offset,
            BinaryErrorKind::MalformedPayload {
                name,
                detail: e.to_string(),
            },
        ),
    }
}

/// The section (index into [`SECTIONS`]) an image invariant belongs to, for locating
/// validation errors.
fn section_of(item: &ImageItem) -> usize {
    match item {
        ImageItem::FormatVersion | ImageItem::Population { .. } => 0,
        ImageItem::Biases | ImageItem::Bias(_) => 1,
        ImageItem::Neurons => 2,
        ImageItem::Latch {
            array: LatchArray::Stp,
            ..
        } => 3,
        ImageItem::Latch {
            array: LatchArray::Ltp,
            ..
        } => 4,
        ImageItem::Sensors
        | ImageItem::Commands
        | ImageItem::Routes
        | ImageItem::Taps
        | ImageItem::Sensor { .. }
        | ImageItem::Command { .. }
        | ImageItem::Route(_)
        | ImageItem::Tap { .. }
        | ImageItem::AerWord(_)
        | ImageItem::Image => 5,
    }
}

/// Read a `.rolls` file; see the module header for what is rejected.
pub fn decode(b: &[u8]) -> Result<ChipImage, BinaryError> {
    let s = sections(b)?;
    let meta = section(SECTIONS[0], s[0])?;
    let biases = section(SECTIONS[1], s[1])?;
    let neurons = section(SECTIONS[2], s[2])?;
    let stp = section(SECTIONS[3], s[3])?;
    let ltp = section(SECTIONS[4], s[4])?;
    let io: Io = section(SECTIONS[5], s[5])?;
    let img = ChipImage {
        meta,
        biases,
        neurons,
        stp,
        ltp,
        sensors: io.sensors,
        commands: io.commands,
        routes: io.routes,
        taps: io.taps,
    };
    if let Err(e) = img.validate() {
        let k = section_of(&e.item);
        return fail(
            s[k].0,
            BinaryErrorKind::InvalidImage {
                name: SECTIONS[k],
                error: e,
            },
        );
    }
    // Only the canonical encoding of an image is accepted, so bytes -> image -> bytes is exact.
    let again = encode(&img).map_err(|e| BinaryError {
        offset: 0,
        kind: BinaryErrorKind::NotReencodable(e.to_string()),
    })?;
    let longest = again.len().max(b.len());
    if let Some(i) = (0..longest).find(|&i| again.get(i) != b.get(i)) {
        return fail(i, BinaryErrorKind::NonCanonical);
    }
    Ok(img)
}

/// Hex blake3 digest of `.rolls` bytes (what `snn inspect` and the reference test print).
pub fn digest(bytes: &[u8]) -> String {
    blake3::hash(bytes).to_hex().to_string()
}
