//! The byte format of the messages between partitions (docs/parallel.md, "Migration and
//! ghosts (the DEM side)"): little-endian, versioned, length-checked and checksummed, so that
//! a short or corrupt buffer is an error naming what was wrong, never a panic.
//!
//! ```text
//! header   magic "EDMP" | version u16 | flags u16 | from u32 | to u32 | records u32 | payload bytes u32
//! payload  records, each:
//!          kind u8 (1 ghost, 2 migrant) | bend_state u8 | wall_touch u8 | held u8 | template u32 | cell u32 | id u64
//!          position 3 f64 | orientation 4 f64 (i j k w) | velocity 3 f64 | omega_body 3 f64 | force 3 f64 | torque 3 f64
//!          migrant only: pairs u32 | walls u32
//!            pairs × (id_lo u64 | id_hi u64 | sphere_lo u32 | sphere_hi u32 | displacement 3 f64)
//!            walls × (sphere u32 | feature u32 | displacement 3 f64 | normal 3 f64)
//!            held bit 0 (cell weights held through the fluid step): weights u32
//!              weights × (cell u32 | weight f64 | cell's fluid velocity 3 f64)
//!            held bit 1 (fluid forces held through the fluid step): cell u32 | force 3 f64 |
//!              added_mass f64 | drag f64 | coupled_force 3 f64 | exchange: volume f64 |
//!              drag_coefficient f64 | velocity 3 f64 | fluid_velocity 3 f64 | other_force 3 f64
//! trailer  FNV-1a 64 of header and payload, u64
//! ```
//!
//! `held` is 0 in a ghost (a ghost deposits nothing, so it needs no held state). Version 2
//! added it (version 1 had a 0 byte there and no held state).

use crate::contact::WallMemory;
use crate::coupling::source::BodyExchange;
use crate::dem::BodyRecord as FluidRecord;
use crate::math::{Quat, Vec3};

/// First bytes of every message.
pub const MAGIC: [u8; 4] = *b"EDMP";
/// The format version this code writes and reads.
pub const VERSION: u16 = 2;
/// [`Message::flags`]: the sender's bodies call for the outflow check before the next step
/// (`coupled::decomposed`: the ranks agree on the serial outflow schedule through it).
pub const FLAG_OUTFLOW_DUE: u16 = 1;
/// The flags this version knows; others are an error.
const KNOWN_FLAGS: u16 = FLAG_OUTFLOW_DUE;
/// [`BodyRecord::held`] bits: the record carries [`Held::weights`], [`Held::fluid`].
const HELD_WEIGHTS: u8 = 1;
const HELD_FLUID: u8 = 2;
/// The held bits this version knows; others are an error.
const KNOWN_HELD: u8 = HELD_WEIGHTS | HELD_FLUID;
/// Bytes of a held fluid record: the cell and 19 doubles.
const HELD_FLUID_BYTES: usize = 4 + 19 * 8;
const HEADER_BYTES: usize = 24;
const TRAILER_BYTES: usize = 8;

/// What a record is for the receiving rank.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RecordKind {
    /// A copy of a body the sender keeps owning.
    Ghost = 1,
    /// A body the receiver owns from now on.
    Migrant = 2,
}

/// A particle-particle contact history of a migrant, by global ids (`id_lo < id_hi`; the
/// displacement is that of body lo relative to body hi, as `PairKey` orders it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairRecord {
    pub id_lo: u64,
    pub id_hi: u64,
    pub sphere_lo: u32,
    pub sphere_hi: u32,
    pub displacement: Vec3,
}

/// A wall contact history of one of a migrant's sub-spheres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallRecord {
    pub sphere: u32,
    pub feature: u32,
    pub memory: WallMemory,
}

/// One cell of a migrant's held cell weights, with the fluid velocity of that cell in the
/// current fluid step (u_w, `coupling::source`, needs it; the receiver may not hold the cell's
/// fields: docs/parallel.md, "Held weights and forces").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeldWeight {
    /// The cell, undecomposed numbering (as every rank's mesh and weights are).
    pub cell: u32,
    pub weight: f64,
    /// The cell's fluid velocity in the current fluid step (m/s).
    pub velocity: Vec3,
}

/// A migrant's coupling state held through the fluid step, which its new owner continues
/// (`coupled::decomposed`): empty without `fluidStep` updates.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Held {
    /// `coupling.weightUpdate fluidStep`: the cell weights the body deposits with until the
    /// fluid step's last sub-step, cells ascending; `None`: none held (weighted afresh).
    pub weights: Option<Vec<HeldWeight>>,
    /// `coupling.forceUpdate fluidStep`: the fluid forces and exchange computed at the
    /// body's first sub-step of the fluid step (`FoamFluid::held_record`); `None`: none held.
    pub fluid: Option<FluidRecord>,
}

/// One body in a message: its whole rigid-body state (forces and torques of the step that
/// ended, which the next half-kick uses), and for a migrant its contact histories and its held
/// coupling state.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyRecord {
    pub kind: RecordKind,
    pub id: u64,
    pub template: u32,
    pub cell: u32,
    pub bend_state: u8,
    pub wall_touch: bool,
    pub position: Vec3,
    pub orientation: Quat,
    pub velocity: Vec3,
    pub omega_body: Vec3,
    pub force: Vec3,
    pub torque: Vec3,
    pub pairs: Vec<PairRecord>,
    pub walls: Vec<WallRecord>,
    /// A migrant's held coupling state (a ghost's is empty).
    pub held: Held,
}

/// A decoded message.
#[derive(Debug, Clone, PartialEq)]
pub struct Message {
    pub from: u32,
    pub to: u32,
    /// The sender's flags ([`FLAG_OUTFLOW_DUE`]); 0 in a message of bodies only.
    pub flags: u16,
    pub records: Vec<BodyRecord>,
}

/// Why a buffer could not be decoded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WireError {
    #[error("partition message: {len} bytes, shorter than the {HEADER_BYTES}-byte header and {TRAILER_BYTES}-byte checksum")]
    TooShort { len: usize },
    #[error("partition message: magic {got:?} is not \"EDMP\" (not a message of this format)")]
    Magic { got: [u8; 4] },
    #[error("partition message: format version {got}, this engine reads version {VERSION}")]
    Version { got: u16 },
    #[error("partition message: header says {header} payload bytes, the buffer holds {actual}")]
    Length { header: usize, actual: usize },
    #[error("partition message: checksum {stored:#018x} does not match the content ({computed:#018x}): the buffer is corrupt")]
    Checksum { stored: u64, computed: u64 },
    #[error("partition message: record {record}: {what} needs {need} bytes at offset {offset}, {have} left")]
    Short { record: usize, what: &'static str, offset: usize, need: usize, have: usize },
    #[error("partition message: record {record}: {what} = {value} is invalid ({hint})")]
    Value { record: usize, what: &'static str, value: String, hint: &'static str },
    #[error("partition message: {extra} bytes after the last of {records} records")]
    Trailing { extra: usize, records: usize },
}

/// The trailer: FNV-1a, 64 bits, of header and payload.
pub fn checksum(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Writes messages (no flags).
pub fn encode(from: u32, to: u32, records: &[BodyRecord]) -> Vec<u8> {
    encode_flagged(from, to, 0, records)
}

/// Writes messages with `flags` in the header.
pub fn encode_flagged(from: u32, to: u32, flags: u16, records: &[BodyRecord]) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER_BYTES + records.len() * 180 + TRAILER_BYTES);
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&flags.to_le_bytes());
    out.extend_from_slice(&from.to_le_bytes());
    out.extend_from_slice(&to.to_le_bytes());
    out.extend_from_slice(&(records.len() as u32).to_le_bytes());
    out.extend_from_slice(&0u32.to_le_bytes());
    let v3 = |out: &mut Vec<u8>, v: &Vec3| v.iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes()));
    for r in records {
        let migrant = r.kind == RecordKind::Migrant;
        let held = if migrant { (if r.held.weights.is_some() { HELD_WEIGHTS } else { 0 }) | (if r.held.fluid.is_some() { HELD_FLUID } else { 0 }) } else { 0 };
        out.extend_from_slice(&[r.kind as u8, r.bend_state, r.wall_touch as u8, held]);
        out.extend_from_slice(&r.template.to_le_bytes());
        out.extend_from_slice(&r.cell.to_le_bytes());
        out.extend_from_slice(&r.id.to_le_bytes());
        v3(&mut out, &r.position);
        r.orientation.coords.iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes()));
        for v in [&r.velocity, &r.omega_body, &r.force, &r.torque] {
            v3(&mut out, v);
        }
        if r.kind == RecordKind::Migrant {
            out.extend_from_slice(&(r.pairs.len() as u32).to_le_bytes());
            out.extend_from_slice(&(r.walls.len() as u32).to_le_bytes());
            for p in &r.pairs {
                out.extend_from_slice(&p.id_lo.to_le_bytes());
                out.extend_from_slice(&p.id_hi.to_le_bytes());
                out.extend_from_slice(&p.sphere_lo.to_le_bytes());
                out.extend_from_slice(&p.sphere_hi.to_le_bytes());
                v3(&mut out, &p.displacement);
            }
            for w in &r.walls {
                out.extend_from_slice(&w.sphere.to_le_bytes());
                out.extend_from_slice(&w.feature.to_le_bytes());
                v3(&mut out, &w.memory.displacement);
                v3(&mut out, &w.memory.normal);
            }
            if let Some(ws) = r.held.weights.as_ref().filter(|_| held & HELD_WEIGHTS != 0) {
                out.extend_from_slice(&(ws.len() as u32).to_le_bytes());
                for w in ws {
                    out.extend_from_slice(&w.cell.to_le_bytes());
                    out.extend_from_slice(&w.weight.to_le_bytes());
                    v3(&mut out, &w.velocity);
                }
            }
            if let Some(f) = r.held.fluid.as_ref().filter(|_| held & HELD_FLUID != 0) {
                out.extend_from_slice(&f.cell.to_le_bytes());
                v3(&mut out, &f.force);
                out.extend_from_slice(&f.added_mass.to_le_bytes());
                out.extend_from_slice(&f.drag.to_le_bytes());
                v3(&mut out, &f.coupled_force);
                let e = &f.exchange;
                out.extend_from_slice(&e.volume.to_le_bytes());
                out.extend_from_slice(&e.drag_coefficient.to_le_bytes());
                for v in [&e.velocity, &e.fluid_velocity, &e.other_force] {
                    v3(&mut out, v);
                }
            }
        }
    }
    let payload = (out.len() - HEADER_BYTES) as u32;
    out[20..24].copy_from_slice(&payload.to_le_bytes());
    let sum = checksum(&out);
    out.extend_from_slice(&sum.to_le_bytes());
    out
}

/// Reads the payload, each read length-checked.
struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
    record: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &'static str) -> Result<&'a [u8], WireError> {
        let have = self.buf.len() - self.pos;
        if have < n {
            return Err(WireError::Short { record: self.record, what, offset: self.pos, need: n, have });
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    fn u8(&mut self, what: &'static str) -> Result<u8, WireError> {
        Ok(self.take(1, what)?[0])
    }

    fn u32(&mut self, what: &'static str) -> Result<u32, WireError> {
        let b = self.take(4, what)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    fn u64(&mut self, what: &'static str) -> Result<u64, WireError> {
        let mut a = [0u8; 8];
        a.copy_from_slice(self.take(8, what)?);
        Ok(u64::from_le_bytes(a))
    }

    fn f64(&mut self, what: &'static str) -> Result<f64, WireError> {
        let x = f64::from_bits(self.u64(what)?);
        if !x.is_finite() {
            return Err(WireError::Value { record: self.record, what, value: format!("{x}"), hint: "must be finite" });
        }
        Ok(x)
    }

    fn vec3(&mut self, what: &'static str) -> Result<Vec3, WireError> {
        Ok(Vec3::new(self.f64(what)?, self.f64(what)?, self.f64(what)?))
    }

    fn bad(&self, what: &'static str, value: impl std::fmt::Display, hint: &'static str) -> WireError {
        WireError::Value { record: self.record, what, value: value.to_string(), hint }
    }
}

/// Reads a message written by [`encode`]; any inconsistency is an error.
pub fn decode(buf: &[u8]) -> Result<Message, WireError> {
    if buf.len() < HEADER_BYTES + TRAILER_BYTES {
        return Err(WireError::TooShort { len: buf.len() });
    }
    let magic = [buf[0], buf[1], buf[2], buf[3]];
    if magic != MAGIC {
        return Err(WireError::Magic { got: magic });
    }
    let version = u16::from_le_bytes([buf[4], buf[5]]);
    if version != VERSION {
        return Err(WireError::Version { got: version });
    }
    let flags = u16::from_le_bytes([buf[6], buf[7]]);
    let word = |k: usize| u32::from_le_bytes([buf[k], buf[k + 1], buf[k + 2], buf[k + 3]]);
    let (from, to, n_records, payload) = (word(8), word(12), word(16) as usize, word(20) as usize);
    let actual = buf.len() - HEADER_BYTES - TRAILER_BYTES;
    if payload != actual {
        return Err(WireError::Length { header: payload, actual });
    }
    let body = &buf[..buf.len() - TRAILER_BYTES];
    let mut s = [0u8; 8];
    s.copy_from_slice(&buf[buf.len() - TRAILER_BYTES..]);
    let (stored, computed) = (u64::from_le_bytes(s), checksum(body));
    if stored != computed {
        return Err(WireError::Checksum { stored, computed });
    }
    let mut r = Reader { buf: body, pos: HEADER_BYTES, record: 0 };
    if flags & !KNOWN_FLAGS != 0 {
        return Err(r.bad("flags", format!("{flags:#06x}"), "bit 0 (outflow due) only"));
    }
    // Every record takes at least 172 bytes: a count beyond that is corrupt, whatever the checksum.
    if n_records > actual / 172 {
        return Err(r.bad("record count", n_records, "more records than the payload can hold"));
    }
    let mut records = Vec::with_capacity(n_records);
    for k in 0..n_records {
        r.record = k;
        let kind = match r.u8("kind")? {
            1 => RecordKind::Ghost,
            2 => RecordKind::Migrant,
            x => return Err(r.bad("kind", x, "1 ghost or 2 migrant")),
        };
        let bend_state = r.u8("bend_state")?;
        if bend_state > 2 {
            return Err(r.bad("bend_state", bend_state, "0, 1 or 2"));
        }
        let wall_touch = match r.u8("wall_touch")? {
            0 => false,
            1 => true,
            x => return Err(r.bad("wall_touch", x, "0 or 1")),
        };
        let held_bits = r.u8("held")?;
        if held_bits & !KNOWN_HELD != 0 || (kind == RecordKind::Ghost && held_bits != 0) {
            return Err(r.bad("held", held_bits, "bits 0 (held weights) and 1 (held fluid forces) in a migrant, 0 in a ghost"));
        }
        let template = r.u32("template")?;
        let cell = r.u32("cell")?;
        let id = r.u64("id")?;
        let position = r.vec3("position")?;
        // Written as (i j k w); `Quaternion::new` takes (w i j k).
        let (i, j, kk, w) = (r.f64("orientation")?, r.f64("orientation")?, r.f64("orientation")?, r.f64("orientation")?);
        let q = nalgebra::Quaternion::new(w, i, j, kk);
        if (q.norm() - 1.0).abs() > 1e-6 {
            return Err(r.bad("orientation", format!("|q| = {}", q.norm()), "a unit quaternion"));
        }
        let orientation = Quat::new_unchecked(q);
        let velocity = r.vec3("velocity")?;
        let omega_body = r.vec3("omega_body")?;
        let force = r.vec3("force")?;
        let torque = r.vec3("torque")?;
        let (mut pairs, mut walls, mut held) = (Vec::new(), Vec::new(), Held::default());
        if kind == RecordKind::Migrant {
            let (np, nw) = (r.u32("pair history count")? as usize, r.u32("wall history count")? as usize);
            let left = r.buf.len() - r.pos;
            if np.saturating_mul(48).saturating_add(nw.saturating_mul(56)) > left {
                return Err(WireError::Short { record: k, what: "contact histories", offset: r.pos, need: np * 48 + nw * 56, have: left });
            }
            for _ in 0..np {
                let p = PairRecord {
                    id_lo: r.u64("pair history id_lo")?,
                    id_hi: r.u64("pair history id_hi")?,
                    sphere_lo: r.u32("pair history sphere_lo")?,
                    sphere_hi: r.u32("pair history sphere_hi")?,
                    displacement: r.vec3("pair history displacement")?,
                };
                if !(p.id_lo < p.id_hi && (p.id_lo == id || p.id_hi == id)) {
                    return Err(r.bad("pair history ids", format!("({}, {}) for body {id}", p.id_lo, p.id_hi), "ascending, one of them the record's body"));
                }
                pairs.push(p);
            }
            for _ in 0..nw {
                let sphere = r.u32("wall history sphere")?;
                let feature = r.u32("wall history feature")?;
                let displacement = r.vec3("wall history displacement")?;
                let normal = r.vec3("wall history normal")?;
                walls.push(WallRecord { sphere, feature, memory: WallMemory { displacement, normal } });
            }
            if held_bits & HELD_WEIGHTS != 0 {
                let n = r.u32("held weight count")? as usize;
                let left = r.buf.len() - r.pos;
                if n.saturating_mul(36) > left {
                    return Err(WireError::Short { record: k, what: "held weights", offset: r.pos, need: n.saturating_mul(36), have: left });
                }
                let mut ws: Vec<HeldWeight> = Vec::with_capacity(n);
                for _ in 0..n {
                    let w = HeldWeight { cell: r.u32("held weight cell")?, weight: r.f64("held weight")?, velocity: r.vec3("held weight velocity")? };
                    if ws.last().is_some_and(|p| p.cell >= w.cell) {
                        return Err(r.bad("held weight cells", format!("{} after {}", w.cell, ws[ws.len() - 1].cell), "ascending, each cell once"));
                    }
                    ws.push(w);
                }
                held.weights = Some(ws);
            }
            if held_bits & HELD_FLUID != 0 {
                let left = r.buf.len() - r.pos;
                if HELD_FLUID_BYTES > left {
                    return Err(WireError::Short { record: k, what: "held fluid forces", offset: r.pos, need: HELD_FLUID_BYTES, have: left });
                }
                let cell = r.u32("held fluid cell")?;
                if cell == u32::MAX {
                    return Err(r.bad("held fluid cell", cell, "a cell (a body in no cell holds no forces)"));
                }
                let (force, added_mass, drag, coupled_force) = (r.vec3("held fluid force")?, r.f64("held added mass")?, r.f64("held drag")?, r.vec3("held coupled force")?);
                let exchange = BodyExchange {
                    volume: r.f64("held exchange volume")?,
                    drag_coefficient: r.f64("held drag coefficient")?,
                    velocity: r.vec3("held exchange velocity")?,
                    fluid_velocity: r.vec3("held exchange fluid velocity")?,
                    other_force: r.vec3("held exchange other force")?,
                };
                held.fluid = Some(FluidRecord::held(id, cell, force, added_mass, drag, coupled_force, exchange));
            }
        }
        records.push(BodyRecord { kind, id, template, cell, bend_state, wall_touch, position, orientation, velocity, omega_body, force, torque, pairs, walls, held });
    }
    if r.pos != r.buf.len() {
        return Err(WireError::Trailing { extra: r.buf.len() - r.pos, records: n_records });
    }
    if !records.windows(2).all(|w| w[0].id < w[1].id) {
        return Err(WireError::Value { record: 0, what: "ids", value: "not ascending".into(), hint: "records in ascending id order, each id once" });
    }
    Ok(Message { from, to, flags, records })
}
