//! Wire format of the socket bench: the raw bytes of the protocol's `#[repr(C)]` messages,
//! the connection Hello and the header check.

use std::io::{self, Read};

use anyhow::bail;
use railcosim_shared::{ContactResult, Header, MAGIC, PROTOCOL_VERSION, RailStates, Role, WheelStates, layout_hash};

/// First message on every connection, from the contact to the server.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct Hello {
    pub(super) magic: u64,
    pub(super) protocol_version: u32,
    /// [`Role::code`] of the sender.
    pub(super) role: u32,
    pub(super) layout_hash: u64,
}

impl Hello {
    pub(super) fn new(role: Role) -> Self {
        Self {
            magic: MAGIC,
            protocol_version: PROTOCOL_VERSION,
            role: role.code(),
            layout_hash: layout_hash(),
        }
    }

    /// Checks a received hello; returns the contact index it names.
    pub(super) fn contact(&self, contacts: usize) -> anyhow::Result<u8> {
        if self.magic != MAGIC {
            bail!(
                "peer is not a railcosim socket peer (magic {:016x}, expected {MAGIC:016x})",
                self.magic
            );
        }
        if self.protocol_version != PROTOCOL_VERSION {
            bail!(
                "peer speaks protocol version {}, this build speaks version {PROTOCOL_VERSION}",
                self.protocol_version
            );
        }
        if self.layout_hash != layout_hash() {
            bail!(
                "peer's message layout hash is {:016x}, this build's is {:016x}",
                self.layout_hash,
                layout_hash()
            );
        }
        match Role::from_code(self.role) {
            Some(Role::Contact(i)) if (i as usize) < contacts => Ok(i),
            Some(role) => bail!("peer says it is {role}, expected contact.0..contact.{}", contacts - 1),
            None => bail!("peer sent unknown role code {}", self.role),
        }
    }
}

/// Plain-old-data messages that go over the wire as their raw bytes.
///
/// # Safety
/// Implementors are `#[repr(C)]` and `Copy`, consist only of integers and floats (so every bit
/// pattern is a valid value) and have no padding bytes (test `messages_have_no_padding`).
pub(super) unsafe trait Pod: Copy + Default {}

// SAFETY: all four are #[repr(C)] structs of u32/u64/f64 fields and arrays of such structs,
// laid out without padding (checked field by field in the tests).
unsafe impl Pod for Hello {}
unsafe impl Pod for WheelStates {}
unsafe impl Pod for RailStates {}
unsafe impl Pod for ContactResult {}
unsafe impl Pod for Header {}

/// Writes `h` at the start of a payload frame (`--payload`: a header, then padding).
pub(super) fn put_header(frame: &mut [u8], h: &Header) {
    frame[..size_of::<Header>()].copy_from_slice(bytes_of(h));
}

/// The header at the start of a payload frame.
pub(super) fn header_of(frame: &[u8]) -> io::Result<Header> {
    read_pod::<Header>(&mut &frame[..])
}

/// The bytes of a message.
pub(super) fn bytes_of<T: Pod>(value: &T) -> &[u8] {
    // SAFETY: T: Pod has no padding, so all size_of::<T>() bytes behind the reference are
    // initialised; the slice borrows `value` and cannot outlive it.
    unsafe { std::slice::from_raw_parts((value as *const T).cast::<u8>(), size_of::<T>()) }
}

/// Reads one message of type T.
pub(super) fn read_pod<T: Pod>(r: &mut (impl Read + ?Sized)) -> io::Result<T> {
    let mut value = T::default();
    // SAFETY: as in `bytes_of`, the bytes are initialised and exclusively borrowed from
    // `value`; every bit pattern is a valid T, so whatever read_exact writes (also on a partial
    // read) leaves `value` valid.
    let bytes = unsafe { std::slice::from_raw_parts_mut((&mut value as *mut T).cast::<u8>(), size_of::<T>()) };
    r.read_exact(bytes)?;
    Ok(value)
}

pub(super) fn read_byte(r: &mut (impl Read + ?Sized)) -> io::Result<u8> {
    let mut b = [0u8; 1];
    r.read_exact(&mut b)?;
    Ok(b[0])
}

pub(super) fn step_header(role: Role, step: u64) -> Header {
    Header {
        protocol_version: PROTOCOL_VERSION,
        sender: role.code(),
        layout_hash: layout_hash(),
        run_id: 0,
        step,
        send_time_ns: 0,
    }
}

/// Checks a step message's header: version, layout, sender and step.
pub(super) fn check_header(h: &Header, from: Role, step: u64) -> anyhow::Result<()> {
    if h.protocol_version != PROTOCOL_VERSION || h.layout_hash != layout_hash() {
        bail!(
            "message from {from}: protocol version {} / layout {:016x}, expected {PROTOCOL_VERSION} / {:016x}",
            h.protocol_version,
            h.layout_hash,
            layout_hash()
        );
    }
    if h.sender != from.code() {
        bail!(
            "message on {from}'s connection has sender code {}, expected {}",
            h.sender,
            from.code()
        );
    }
    if h.step != step {
        bail!("message from {from}: step {}, expected {step}", h.step);
    }
    Ok(())
}
