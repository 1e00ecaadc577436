//! Connections of the socket bench: Unix and TCP streams and listeners, `poll(2)` over several.

use std::io::{self, Read, Write};
use std::net::{Ipv4Addr, SocketAddr, TcpListener, TcpStream};
use std::os::fd::{AsRawFd, RawFd};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::Path;
use std::time::Duration;

use anyhow::{anyhow, bail};

use super::*;

/// A connected stream of either transport.
pub(super) trait Stream: Read + Write + AsRawFd + Send {
    fn set_timeouts(&self, timeout: Duration) -> io::Result<()>;
}

impl Stream for UnixStream {
    fn set_timeouts(&self, timeout: Duration) -> io::Result<()> {
        self.set_read_timeout(Some(timeout))?;
        self.set_write_timeout(Some(timeout))
    }
}

impl Stream for TcpStream {
    fn set_timeouts(&self, timeout: Duration) -> io::Result<()> {
        self.set_read_timeout(Some(timeout))?;
        self.set_write_timeout(Some(timeout))
    }
}

pub(super) type Conn = Box<dyn Stream>;

pub(super) enum Listener {
    Uds(UnixListener),
    Tcp(TcpListener),
}

/// A TCP address of the bench: 127.0.0.1 only.
pub(super) fn loopback_addr(addr: &str) -> anyhow::Result<SocketAddr> {
    let parsed: SocketAddr = addr
        .parse()
        .with_context(|| format!("'{addr}' is not a TCP address (expected 127.0.0.1:PORT)"))?;
    if parsed.ip() != Ipv4Addr::LOCALHOST {
        bail!("TCP address '{addr}' is not on 127.0.0.1; the bench only uses the loopback interface");
    }
    Ok(parsed)
}

impl Listener {
    pub(super) fn bind(transport: Transport, addr: &str) -> anyhow::Result<Self> {
        Ok(match transport {
            Transport::Uds => {
                Listener::Uds(UnixListener::bind(addr).with_context(|| format!("listening on socket {addr}"))?)
            }
            Transport::Tcp => {
                let a = loopback_addr(addr)?;
                Listener::Tcp(TcpListener::bind(a).with_context(|| format!("listening on {a}"))?)
            }
            t => bail!("transport {t} has no sockets"),
        })
    }

    /// The address contacts connect to.
    pub(super) fn local_addr(&self) -> anyhow::Result<String> {
        match self {
            Listener::Uds(l) => {
                let a = l.local_addr().context("address of the listening socket")?;
                a.as_pathname()
                    .and_then(Path::to_str)
                    .map(str::to_string)
                    .ok_or_else(|| anyhow!("listening socket has no UTF-8 path"))
            }
            Listener::Tcp(l) => Ok(l.local_addr().context("address of the listening socket")?.to_string()),
        }
    }

    pub(super) fn fd(&self) -> RawFd {
        match self {
            Listener::Uds(l) => l.as_raw_fd(),
            Listener::Tcp(l) => l.as_raw_fd(),
        }
    }

    /// Accepts one connection, waiting at most `timeout`.
    pub(super) fn accept(&self, timeout: Duration) -> anyhow::Result<Conn> {
        Poller::default().wait(&[self.fd()], &[true], timeout)?;
        let conn: Conn = match self {
            Listener::Uds(l) => Box::new(l.accept()?.0),
            Listener::Tcp(l) => {
                let (s, _) = l.accept()?;
                s.set_nodelay(true)?;
                Box::new(s)
            }
        };
        conn.set_timeouts(IO_TIMEOUT)?;
        Ok(conn)
    }
}

pub(super) fn connect(transport: Transport, addr: &str) -> anyhow::Result<Conn> {
    let conn: Conn = match transport {
        Transport::Uds => Box::new(UnixStream::connect(addr).with_context(|| format!("connecting to socket {addr}"))?),
        Transport::Tcp => {
            let a = loopback_addr(addr)?;
            let s = TcpStream::connect_timeout(&a, IO_TIMEOUT).with_context(|| format!("connecting to {a}"))?;
            s.set_nodelay(true)?;
            Box::new(s)
        }
        t => bail!("transport {t} has no sockets"),
    };
    conn.set_timeouts(IO_TIMEOUT)?;
    Ok(conn)
}

/// `poll(2)` over a set of descriptors, reusing its buffers from call to call. With a `spin`
/// budget it first polls without blocking, yielding the CPU between looks, as the SDK's
/// participants poll their subscribers (`railcosim_shared::participant`, "Waiting"): the
/// sockets get the same waiting strategy as shared memory, each look a system call.
#[derive(Default)]
pub(super) struct Poller {
    pub(super) pfds: Vec<libc::pollfd>,
    pub(super) index: Vec<usize>,
    pub(super) ready: Vec<usize>,
    pub(super) spin: Duration,
}

impl Poller {
    /// A poller that looks for `spin` with yields before it blocks.
    pub(super) fn with_spin(spin: Duration) -> Self {
        Poller {
            spin,
            ..Default::default()
        }
    }

    /// One `poll(2)` of at most `ms` milliseconds: the number of ready descriptors.
    fn poll_for(&mut self, ms: libc::c_int) -> io::Result<libc::c_int> {
        loop {
            // SAFETY: `pfds` is a live array of `pfds.len()` pollfd structs; poll writes only
            // their `revents` fields.
            let rc = unsafe { libc::poll(self.pfds.as_mut_ptr(), self.pfds.len() as libc::nfds_t, ms) };
            if rc >= 0 {
                return Ok(rc);
            }
            let e = io::Error::last_os_error();
            if e.kind() != io::ErrorKind::Interrupted {
                return Err(e);
            }
        }
    }

    /// Blocks until at least one of the descriptors `fds[i]` with `waiting[i]` is readable (or
    /// closed or in error, which the following read reports); returns the indices of those.
    pub(super) fn wait(&mut self, fds: &[RawFd], waiting: &[bool], timeout: Duration) -> io::Result<&[usize]> {
        self.pfds.clear();
        self.index.clear();
        self.ready.clear();
        for (i, (&fd, &w)) in fds.iter().zip(waiting).enumerate() {
            if w {
                self.pfds.push(libc::pollfd {
                    fd,
                    events: libc::POLLIN,
                    revents: 0,
                });
                self.index.push(i);
            }
        }
        let t0 = std::time::Instant::now();
        let mut found = 0;
        while !self.spin.is_zero() && t0.elapsed() < self.spin {
            found = self.poll_for(0)?;
            if found > 0 {
                break;
            }
            std::thread::yield_now();
        }
        if found == 0 {
            let ms = timeout.as_millis().min(libc::c_int::MAX as u128) as libc::c_int;
            if self.poll_for(ms)? == 0 {
                return Err(io::Error::new(
                    io::ErrorKind::TimedOut,
                    format!("nothing arrived within {} s", timeout.as_secs_f64()),
                ));
            }
        }
        for (p, &i) in self.pfds.iter().zip(&self.index) {
            if p.revents != 0 {
                self.ready.push(i);
            }
        }
        Ok(&self.ready)
    }
}
