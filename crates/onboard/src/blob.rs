//! The compiled-rover blob (`.qsc`): a versioned, checksummed container of typed sections,
//! read in place (no copy, no allocation) and validated once when loaded.
//!
//! Layout, little-endian: the magic `QSC\0`, the format version (`u32`), the payload's length
//! in bytes (`u64`) and its FNV-1a 64-bit checksum (`u64`); then the payload, a sequence of
//! sections, each a header of four `u32` (tag, width of an element in bytes: 1, 4 or 8,
//! element count, 0) followed by its elements, padded with zeros to a multiple of 8 bytes.

/// The first four bytes of a blob.
pub const MAGIC: [u8; 4] = *b"QSC\0";
/// The format version this crate reads and writes.
pub const VERSION: u32 = 1;
/// Bytes before the payload.
pub const HEADER_BYTES: usize = 24;
/// The marker of an absent index (a contact without lateral force, a joint-less root).
pub const NONE: u32 = u32::MAX;

/// Declares the section tags once: the enum (numbered from 1 in the order written), the table
/// that reads a tag back and each section's element width in bytes.
macro_rules! tags {
    ($(#[$first_doc:meta])* $first:ident : $first_width:literal,
     $($(#[$doc:meta])* $name:ident : $width:literal,)*) => {
        /// The sections of a blob (see [`crate::layout`] for their contents).
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        #[repr(u32)]
        pub enum Tag {
            $(#[$first_doc])* $first = 1,
            $($(#[$doc])* $name,)*
        }

        const ALL: &[Tag] = &[Tag::$first, $(Tag::$name,)*];

        impl Tag {
            /// The width in bytes of an element of this section.
            pub fn width(self) -> usize {
                match self {
                    Tag::$first => $first_width,
                    $(Tag::$name => $width,)*
                }
            }
        }
    };
}

tags! {
    /// Sizes and offsets (`u32`, [`crate::layout::Meta`] order).
    Meta: 4,
    /// Real settings (`f64`, [`crate::layout::Reals`] order).
    Reals: 8,
    /// The coefficient tape's initial registers (`f64`).
    TapeInit: 8,
    /// Its instructions (`u32`, four each: operation, destination, a, b).
    TapeCode: 4,
    /// Its output registers (`u32`).
    TapeOut: 4,
    /// Per part position, 13 `u32` (see [`crate::layout::PART_WORDS`]).
    Parts: 4,
    /// The accumulated columns of every part, concatenated.
    Columns: 4,
    /// Own entries, pairs (output index, slot).
    Own: 4,
    /// Children, pairs (child position, start of its slot map in [`Tag::Maps`]).
    Children: 4,
    /// Slot maps of the children (`NONE` for a slot that does not land).
    Maps: 4,
    /// Skipped slots of every part.
    Skip: 4,
    /// Kept slots of every part.
    Kept: 4,
    /// Start of each position's slots in the accumulator.
    AccOffset: 4,
    /// Rows, four `u32` each: kind (0 a joint's axis, 1 a global component), position, joint
    /// or component, degree of freedom.
    Rows: 4,
    /// The rows that meet no chord.
    Plain: 4,
    /// Loop groups, six `u32` each: starts and lengths of its rows, chords and columns in
    /// [`Tag::GroupPool`].
    Groups: 4,
    /// The groups' rows, chords and columns.
    GroupPool: 4,
    /// The active balance components.
    Active: 4,
    /// Per column of interest, 1 for a motor torque.
    Torque: 4,
    /// Per wheel, three `u32`: the columns of its normal, tangential and lateral (or `NONE`)
    /// forces.
    Wheels: 4,
    /// The motor columns.
    Motors: 4,
    /// The motors' torque limits (`f64`).
    Limits: 8,
    /// Per loop group of the closure, eleven `u32` ([`crate::layout::LOOP_WORDS`]): starts
    /// and lengths of its tape's registers, instructions and outputs, its number of residuals,
    /// and start and length of its variables and of its dependent angles in
    /// [`Tag::LoopVars`].
    Loops: 4,
    /// The closure tapes' initial registers (`f64`).
    LoopInit: 8,
    /// Their instructions.
    LoopCode: 4,
    /// Their output registers.
    LoopOut: 4,
    /// Names, newline-separated (`u8`): the model, the state variables, the motors, the
    /// contacts.
    Names: 1,
    /// The state variables' default values (`f64`, a closed state).
    Defaults: 8,
    /// The loop groups' variables (state indices, the order of their Jacobian columns) and
    /// dependent angles (places among those variables).
    LoopVars: 4,
    /// The odometry tape's initial registers (`f64`; see [`crate::odometry`]).
    OdoInit: 8,
    /// Its instructions.
    OdoCode: 4,
    /// Its output registers: the attitude (9), then per wheel its centre, axle, spoke and
    /// radius ([`crate::odometry::WHEEL_OUTPUTS`]).
    OdoOut: 4,
    /// Per wheel, [`crate::odometry::WHEEL_WORDS`] `u32`: the state index of its contact angle
    /// (`NONE` when it is not a variable of its own) and its encoder's sign.
    OdoWheels: 4,
    /// The odometry's settings (`f64`): least travel of an estimate, slip tolerance.
    OdoReals: 8,
    /// Per rolling-resistance input (the coefficient tape's inputs after the state), the
    /// Hertz-Foeppl coefficient `base` of its contact's torque `base N^1.5` (`f64`).
    RollingBase: 8,
    /// Per rolling-resistance input, the column of its contact's normal force.
    RollingNormal: 4,
}

/// Number of tags.
pub const TAGS: usize = ALL.len();

impl Tag {
    fn from_u32(t: u32) -> Option<Tag> {
        ALL.get((t as usize).checked_sub(1)?).copied()
    }
}

/// Why a blob was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoadError {
    /// Not a compiled rover (wrong magic).
    NotABlob,
    /// Another format version: compile the model again with this version.
    Version(u32),
    /// Shorter than its header says (a truncated file).
    Truncated,
    /// The checksum does not match (a corrupted file).
    Checksum,
    /// A section is malformed, missing or repeated, or an index points outside its array.
    Malformed(Tag),
    /// An unknown section tag.
    UnknownSection(u32),
    /// The memory given is smaller than [`crate::required_f64s`].
    Memory {
        /// Values needed.
        needed: usize,
        /// Values given.
        given: usize,
    },
    /// The model uses something this allocator does not compute: compile without it. (No
    /// blob this version writes is refused so; rolling resistance, once, was.)
    Unsupported(&'static str),
}

impl core::fmt::Display for LoadError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            LoadError::NotABlob => write!(
                f,
                "not a compiled rover (the file does not start with `QSC`): make one with `quasistatic compile MODEL -o ROVER.qsc`"
            ),
            LoadError::Version(v) => write!(
                f,
                "compiled rover of format version {v}, this allocator reads version {VERSION}: compile the model again"
            ),
            LoadError::Truncated => {
                write!(f, "the compiled rover is truncated: copy the file again")
            }
            LoadError::Checksum => write!(
                f,
                "the compiled rover's checksum does not match (a corrupted file): copy or compile it again"
            ),
            LoadError::Malformed(t) => write!(
                f,
                "section {t:?} of the compiled rover is malformed: compile the model again"
            ),
            LoadError::UnknownSection(t) => write!(
                f,
                "unknown section {t} in the compiled rover: compile the model again with this version"
            ),
            LoadError::Memory { needed, given } => write!(
                f,
                "the allocator needs {needed} f64 values of memory, {given} were given (see qs_required_bytes)"
            ),
            LoadError::Unsupported(what) => write!(
                f,
                "the compiled rover uses {what}, which the onboard allocator does not compute"
            ),
        }
    }
}

impl core::error::Error for LoadError {}

/// FNV-1a, 64 bits: a checksum against truncation and corruption, not an authentication.
pub fn checksum(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

fn read_u32(bytes: &[u8], at: usize) -> Option<u32> {
    let b = bytes.get(at..at + 4)?;
    Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

fn read_u64(bytes: &[u8], at: usize) -> Option<u64> {
    let b = bytes.get(at..at + 8)?;
    let mut a = [0u8; 8];
    a.copy_from_slice(b);
    Some(u64::from_le_bytes(a))
}

/// A blob's sections, borrowed from its bytes.
#[derive(Debug, Clone, Copy)]
pub struct Blob<'a> {
    bytes: &'a [u8],
    /// Per tag: byte offset of the first element and element count (`usize::MAX` offset for
    /// an absent section).
    sections: [(usize, usize); TAGS],
}

impl<'a> Blob<'a> {
    /// Reads the header and the section table of `bytes`, checking the magic, the version,
    /// the length and the checksum. The contents are validated by [`crate::layout`].
    pub fn parse(bytes: &'a [u8]) -> Result<Blob<'a>, LoadError> {
        if bytes.get(..4) != Some(&MAGIC[..]) {
            return Err(LoadError::NotABlob);
        }
        let version = read_u32(bytes, 4).ok_or(LoadError::Truncated)?;
        if version != VERSION {
            return Err(LoadError::Version(version));
        }
        let len = read_u64(bytes, 8).ok_or(LoadError::Truncated)?;
        let sum = read_u64(bytes, 16).ok_or(LoadError::Truncated)?;
        let end = usize::try_from(len)
            .ok()
            .and_then(|l| l.checked_add(HEADER_BYTES))
            .ok_or(LoadError::Truncated)?;
        let payload = bytes.get(HEADER_BYTES..end).ok_or(LoadError::Truncated)?;
        if checksum(payload) != sum {
            return Err(LoadError::Checksum);
        }
        let mut sections = [(usize::MAX, 0); TAGS];
        let mut at = HEADER_BYTES;
        while at < end {
            let tag = read_u32(bytes, at).ok_or(LoadError::Truncated)?;
            let t = Tag::from_u32(tag).ok_or(LoadError::UnknownSection(tag))?;
            let width = read_u32(bytes, at + 4).ok_or(LoadError::Truncated)? as usize;
            let count = read_u32(bytes, at + 8).ok_or(LoadError::Truncated)? as usize;
            let slot = &mut sections[t as usize - 1];
            if width != t.width() || slot.0 != usize::MAX {
                return Err(LoadError::Malformed(t));
            }
            let data = at + 16;
            let size = count.checked_mul(width).ok_or(LoadError::Malformed(t))?;
            let next = data
                .checked_add(size.div_ceil(8) * 8)
                .ok_or(LoadError::Malformed(t))?;
            if next > end {
                return Err(LoadError::Malformed(t));
            }
            *slot = (data, count);
            at = next;
        }
        Ok(Blob { bytes, sections })
    }

    /// Number of elements of section `t` (0 when absent).
    pub fn len(&self, t: Tag) -> usize {
        self.sections[t as usize - 1].1
    }

    /// True when section `t` is present.
    pub fn has(&self, t: Tag) -> bool {
        self.sections[t as usize - 1].0 != usize::MAX
    }

    /// Element `i` of the `u32` section `t`; [`NONE`] outside it (validation keeps every
    /// index the allocator follows inside).
    #[inline]
    pub fn u(&self, t: Tag, i: usize) -> u32 {
        let (at, count) = self.sections[t as usize - 1];
        if i >= count {
            return NONE;
        }
        read_u32(self.bytes, at + 4 * i).unwrap_or(NONE)
    }

    /// [`Blob::u`] as an index.
    #[inline]
    pub fn ix(&self, t: Tag, i: usize) -> usize {
        self.u(t, i) as usize
    }

    /// Element `i` of the `f64` section `t`; NaN outside it.
    #[inline]
    pub fn f(&self, t: Tag, i: usize) -> f64 {
        let (at, count) = self.sections[t as usize - 1];
        if i >= count {
            return f64::NAN;
        }
        read_u64(self.bytes, at + 8 * i).map_or(f64::NAN, f64::from_bits)
    }

    /// The raw bytes of section `t` (empty when absent): for loops over whole sections,
    /// which read fixed-size chunks without a bounds check per element.
    pub fn section(&self, t: Tag) -> &'a [u8] {
        let (at, count) = self.sections[t as usize - 1];
        if at == usize::MAX {
            return &[];
        }
        self.bytes.get(at..at + count * t.width()).unwrap_or(&[])
    }

    /// Where the elements of section `t` lie in the blob's bytes (`None` when absent): for
    /// tools that inspect or alter a compiled rover.
    pub fn range(&self, t: Tag) -> Option<core::ops::Range<usize>> {
        let (at, count) = self.sections[t as usize - 1];
        (at != usize::MAX).then(|| at..at + count * t.width())
    }

    /// The bytes of the `u8` section `t`.
    pub fn bytes_of(&self, t: Tag) -> &'a [u8] {
        let (at, count) = self.sections[t as usize - 1];
        if at == usize::MAX {
            return &[];
        }
        self.bytes.get(at..at + count).unwrap_or(&[])
    }
}

/// The blob writer (`quasistatic compile`), with `alloc`.
#[cfg(feature = "write")]
pub mod write {
    extern crate alloc;
    use super::{HEADER_BYTES, MAGIC, Tag, VERSION, checksum};
    use alloc::vec::Vec;

    /// Sections collected in order, then written with their header.
    #[derive(Debug, Default)]
    pub struct Writer {
        payload: Vec<u8>,
    }

    impl Writer {
        /// An empty blob.
        pub fn new() -> Writer {
            Writer::default()
        }

        fn section(&mut self, t: Tag, count: usize, data: impl Iterator<Item = u8>) {
            for w in [t as u32, t.width() as u32, count as u32, 0] {
                self.payload.extend_from_slice(&w.to_le_bytes());
            }
            self.payload.extend(data);
            while !self.payload.len().is_multiple_of(8) {
                self.payload.push(0);
            }
        }

        /// A `u32` section.
        pub fn u32s(&mut self, t: Tag, values: &[u32]) {
            debug_assert_eq!(t.width(), 4);
            self.section(t, values.len(), values.iter().flat_map(|v| v.to_le_bytes()));
        }

        /// An `f64` section.
        pub fn f64s(&mut self, t: Tag, values: &[f64]) {
            debug_assert_eq!(t.width(), 8);
            self.section(t, values.len(), values.iter().flat_map(|v| v.to_le_bytes()));
        }

        /// A byte section.
        pub fn bytes(&mut self, t: Tag, values: &[u8]) {
            debug_assert_eq!(t.width(), 1);
            self.section(t, values.len(), values.iter().copied());
        }

        /// The blob: header and payload.
        pub fn finish(self) -> Vec<u8> {
            let mut out = Vec::with_capacity(HEADER_BYTES + self.payload.len());
            out.extend_from_slice(&MAGIC);
            out.extend_from_slice(&VERSION.to_le_bytes());
            out.extend_from_slice(&(self.payload.len() as u64).to_le_bytes());
            out.extend_from_slice(&checksum(&self.payload).to_le_bytes());
            out.extend_from_slice(&self.payload);
            out
        }
    }
}
