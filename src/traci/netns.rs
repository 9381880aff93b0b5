//! Keeps SUMO's TraCI port away from other hosts: SUMO runs in a private network namespace.
//!
//! SUMO (1.15 at least) binds `--remote-port` on every interface (`0.0.0.0`) until a client
//! connects, and again after every restart; whoever connects first drives it, and TraCI
//! `load` can hand it any option, output files included. So the launcher starts SUMO in a
//! network namespace of its own (with an unprivileged user namespace around it when we are
//! not root, like `unshare --user --net`), whose only interface is a loopback of its own: no
//! other host, and no other process of this one, can reach the port.
//!
//! To reach it ourselves, the child makes one unconnected TCP socket inside the new namespace
//! before it `exec`s SUMO and passes it to us over a Unix socket pair. A socket belongs to the
//! namespace it was made in, so connecting it to `127.0.0.1:<port>` from our process reaches
//! SUMO's private loopback. Linux lets a TCP socket whose connect was refused connect again,
//! so the launcher's retries while SUMO loads use this one socket.
//!
//! Where the kernel forbids both namespaces (a container without user namespaces,
//! `user.max_user_namespaces = 0`), the launcher starts SUMO as before and warns once.
//!
//! Everything that runs in the child between `fork` and `exec` is a raw system call on
//! memory prepared before the fork (no allocation, no locks).

use std::io;
use std::net::Ipv4Addr;
use std::os::fd::{AsRawFd, FromRawFd, OwnedFd, RawFd};
use std::os::unix::net::UnixStream;
use std::os::unix::process::CommandExt as _;
use std::process::Command;
use std::time::Duration;

/// Environment variable that turns the private network off (`0`, `off`, `no`, `false`): SUMO
/// then listens on all interfaces while it waits for us, as SUMO itself does.
pub const NETNS_ENV: &str = "TRACO_SUMO_NETNS";

/// Whether the user turned the private network off with [`NETNS_ENV`].
pub(crate) fn disabled_by_env() -> bool {
    std::env::var(NETNS_ENV).is_ok_and(|v| {
        matches!(
            v.trim().to_ascii_lowercase().as_str(),
            "0" | "off" | "no" | "false"
        )
    })
}

/// The steps of entering the namespace, named in the fallback warning.
const STAGES: [&str; 7] = [
    "unshare",
    "write /proc/self/setgroups",
    "write /proc/self/uid_map",
    "write /proc/self/gid_map",
    "bring up loopback",
    "create the TCP socket",
    "pass the socket",
];
const STAGE_UNSHARE: u8 = 0;
const STAGE_SETGROUPS: u8 = 1;
const STAGE_UID_MAP: u8 = 2;
const STAGE_GID_MAP: u8 = 3;
const STAGE_LOOPBACK: u8 = 4;
const STAGE_SOCKET: u8 = 5;
const STAGE_SEND: u8 = 6;

/// Message tags on the socket pair: the child's socket follows, or a failure report.
const TAG_SOCKET: u8 = b'S';
const TAG_FAILED: u8 = b'E';

/// What the child sent over the socket pair.
pub(crate) enum Received {
    /// Its TCP socket inside the private network.
    Socket(OwnedFd),
    /// It could not enter the private network (and did not run SUMO).
    Failed(SetupFailure),
    /// No message (the child failed before or after, e.g. at `exec`).
    Nothing(io::Error),
}

/// Why the child could not enter a private network.
#[derive(Debug)]
pub(crate) struct SetupFailure {
    stage: &'static str,
    error: io::Error,
}

impl std::fmt::Display for SetupFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.stage, self.error)
    }
}

/// A fixed-size byte string prepared before `fork`.
#[derive(Clone, Copy)]
struct Line {
    bytes: [u8; 48],
    len: usize,
}

impl Line {
    fn new(text: &str) -> Line {
        let mut bytes = [0u8; 48];
        let len = text.len().min(bytes.len());
        bytes[..len].copy_from_slice(&text.as_bytes()[..len]);
        Line { bytes, len }
    }
    fn as_bytes(&self) -> &[u8] {
        &self.bytes[..self.len]
    }
}

/// What the child does before `exec`, prepared in the parent.
#[derive(Clone, Copy)]
struct Plan {
    /// Our end of the pair is the parent's; this one is the child's (close-on-exec).
    child_end: RawFd,
    /// Root may make a network namespace without a user namespace (keeping root's access
    /// to every file); others need the user namespace.
    network_only_first: bool,
    uid_map: Line,
    gid_map: Line,
}

/// A socket pair set up for one launch: install it on the command, spawn, then take the
/// socket (or the reason there is none).
pub(crate) struct PrivateNetwork {
    parent_end: UnixStream,
    child_end: Option<UnixStream>,
    plan: Plan,
}

impl PrivateNetwork {
    /// Makes the socket pair and the plan.
    pub(crate) fn prepare() -> io::Result<PrivateNetwork> {
        let (parent_end, child_end) = UnixStream::pair()?;
        // SAFETY: getuid/getgid/geteuid cannot fail.
        let (uid, gid, euid) = unsafe { (libc::getuid(), libc::getgid(), libc::geteuid()) };
        let plan = Plan {
            child_end: child_end.as_raw_fd(),
            network_only_first: euid == 0,
            uid_map: Line::new(&format!("0 {uid} 1\n")),
            gid_map: Line::new(&format!("0 {gid} 1\n")),
        };
        Ok(PrivateNetwork {
            parent_end,
            child_end: Some(child_end),
            plan,
        })
    }

    /// Makes `command`'s child enter a private network before it runs SUMO.
    pub(crate) fn install(&self, command: &mut Command) {
        let plan = self.plan;
        // SAFETY: `enter` makes only async-signal-safe system calls on memory owned by the
        // closure (copied before the fork), as `pre_exec` requires.
        unsafe {
            command.pre_exec(move || enter(&plan));
        }
    }

    /// After `spawn` (which returns once the child has `exec`ed or failed, so its message
    /// is there): the child's TCP socket inside its namespace, or why there is none.
    pub(crate) fn receive(mut self) -> Received {
        drop(self.child_end.take());
        let lost = |e: io::Error| Received::Nothing(e);
        let (tag, payload, fd) = match receive_message(&self.parent_end) {
            Ok(m) => m,
            Err(e) => return lost(e),
        };
        match (tag, fd) {
            (TAG_SOCKET, Some(fd)) => match set_send_timeout(&fd, Duration::from_secs(2)) {
                Ok(()) => Received::Socket(fd),
                Err(e) => lost(e),
            },
            (TAG_FAILED, _) => {
                let stage = STAGES
                    .get(payload[0] as usize)
                    .copied()
                    .unwrap_or("namespace setup");
                let errno = i32::from_ne_bytes([payload[1], payload[2], payload[3], payload[4]]);
                Received::Failed(SetupFailure {
                    stage,
                    error: io::Error::from_raw_os_error(errno),
                })
            }
            _ => lost(io::Error::new(
                io::ErrorKind::InvalidData,
                "no socket from the child",
            )),
        }
    }
}

/// Connects `socket` (made inside SUMO's namespace) to SUMO's port on that namespace's
/// loopback. Loopback connects finish or fail at once; the send timeout bounds the rest.
pub(crate) fn connect(socket: &OwnedFd, port: u16) -> io::Result<()> {
    let addr = libc::sockaddr_in {
        sin_family: libc::AF_INET as libc::sa_family_t,
        sin_port: port.to_be(),
        sin_addr: libc::in_addr {
            s_addr: u32::from(Ipv4Addr::LOCALHOST).to_be(),
        },
        sin_zero: [0; 8],
    };
    loop {
        // SAFETY: `addr` is a valid sockaddr_in of the given length.
        let r = unsafe {
            libc::connect(
                socket.as_raw_fd(),
                (&addr as *const libc::sockaddr_in).cast(),
                std::mem::size_of::<libc::sockaddr_in>() as libc::socklen_t,
            )
        };
        if r == 0 {
            return Ok(());
        }
        let e = io::Error::last_os_error();
        if e.kind() != io::ErrorKind::Interrupted {
            return Err(e);
        }
    }
}

fn set_send_timeout(fd: &OwnedFd, timeout: Duration) -> io::Result<()> {
    let tv = libc::timeval {
        tv_sec: timeout.as_secs() as libc::time_t,
        tv_usec: timeout.subsec_micros() as libc::suseconds_t,
    };
    // SAFETY: a valid timeval of the given length.
    let r = unsafe {
        libc::setsockopt(
            fd.as_raw_fd(),
            libc::SOL_SOCKET,
            libc::SO_SNDTIMEO,
            (&tv as *const libc::timeval).cast(),
            std::mem::size_of::<libc::timeval>() as libc::socklen_t,
        )
    };
    if r == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

/// Control-message space for one file descriptor, aligned for `cmsghdr`.
#[repr(C, align(8))]
struct ControlBuffer([u8; 64]);

/// Receives one message (tag byte, 5 payload bytes) and the descriptor it may carry.
fn receive_message(from: &UnixStream) -> io::Result<(u8, [u8; 5], Option<OwnedFd>)> {
    let mut data = [0u8; 6];
    let mut control = ControlBuffer([0; 64]);
    let mut iov = libc::iovec {
        iov_base: data.as_mut_ptr().cast(),
        iov_len: data.len(),
    };
    // SAFETY: zeroed msghdr, then pointed at live buffers of the given sizes.
    let mut msg: libc::msghdr = unsafe { std::mem::zeroed() };
    msg.msg_iov = &mut iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control.0.as_mut_ptr().cast();
    msg.msg_controllen = control.0.len() as _;
    // SAFETY: msg describes valid buffers; MSG_DONTWAIT: the child has written already.
    let n = unsafe {
        libc::recvmsg(
            from.as_raw_fd(),
            &mut msg,
            libc::MSG_DONTWAIT | libc::MSG_CMSG_CLOEXEC,
        )
    };
    if n < 0 {
        return Err(io::Error::last_os_error());
    }
    let mut fd = None;
    // SAFETY: the CMSG_* helpers walk the control buffer recvmsg filled in.
    unsafe {
        let mut cmsg = libc::CMSG_FIRSTHDR(&msg);
        while !cmsg.is_null() {
            if (*cmsg).cmsg_level == libc::SOL_SOCKET && (*cmsg).cmsg_type == libc::SCM_RIGHTS {
                let raw: RawFd = std::ptr::read_unaligned(libc::CMSG_DATA(cmsg).cast());
                fd = Some(OwnedFd::from_raw_fd(raw));
            }
            cmsg = libc::CMSG_NXTHDR(&msg, cmsg);
        }
    }
    if n == 0 {
        return Err(io::Error::new(
            io::ErrorKind::UnexpectedEof,
            "the child closed the socket pair without a message",
        ));
    }
    let mut payload = [0u8; 5];
    payload.copy_from_slice(&data[1..6]);
    Ok((data[0], payload, fd))
}

/// In the child, between `fork` and `exec`: enter a private network namespace, bring its
/// loopback up, make a TCP socket in it and pass it to the parent. On failure the stage and
/// errno go to the parent and the child ends without running SUMO (`spawn` fails), so SUMO
/// never runs exposed by accident; the parent decides whether to start it plainly. Only raw
/// system calls.
fn enter(plan: &Plan) -> io::Result<()> {
    let fail = |stage: u8, errno: i32| {
        let e = errno.to_ne_bytes();
        send_message(
            plan.child_end,
            [TAG_FAILED, stage, e[0], e[1], e[2], e[3]],
            -1,
        );
        Err(io::Error::from_raw_os_error(errno))
    };
    if let Err((stage, errno)) = enter_namespace(plan) {
        return fail(stage, errno);
    }
    // SAFETY: raw system calls on a fresh descriptor.
    let socket = unsafe { libc::socket(libc::AF_INET, libc::SOCK_STREAM | libc::SOCK_CLOEXEC, 0) };
    if socket < 0 {
        return fail(STAGE_SOCKET, errno());
    }
    let sent = send_message(plan.child_end, [TAG_SOCKET, 0, 0, 0, 0, 0], socket);
    let send_errno = errno();
    // SAFETY: our own descriptor; the parent holds its copy.
    unsafe { libc::close(socket) };
    if !sent {
        return fail(STAGE_SEND, send_errno);
    }
    Ok(())
}

fn errno() -> i32 {
    io::Error::last_os_error().raw_os_error().unwrap_or(0)
}

fn enter_namespace(plan: &Plan) -> Result<(), (u8, i32)> {
    // SAFETY: unshare only changes this (single-threaded, forked) process.
    let unshare = |flags: libc::c_int| unsafe { libc::unshare(flags) } == 0;
    let with_user = libc::CLONE_NEWUSER | libc::CLONE_NEWNET;
    let user_namespace = if plan.network_only_first && unshare(libc::CLONE_NEWNET) {
        false
    } else if unshare(with_user) {
        true
    } else {
        return Err((STAGE_UNSHARE, errno()));
    };
    if user_namespace {
        // Without `deny`, an unprivileged process may not write its gid_map. Old kernels
        // have no setgroups file, and need none.
        if let Err(e) = write_file(c"/proc/self/setgroups", b"deny") {
            if e != libc::ENOENT {
                return Err((STAGE_SETGROUPS, e));
            }
        }
        write_file(c"/proc/self/uid_map", plan.uid_map.as_bytes())
            .map_err(|e| (STAGE_UID_MAP, e))?;
        write_file(c"/proc/self/gid_map", plan.gid_map.as_bytes())
            .map_err(|e| (STAGE_GID_MAP, e))?;
    }
    loopback_up().map_err(|e| (STAGE_LOOPBACK, e))
}

fn write_file(path: &std::ffi::CStr, bytes: &[u8]) -> Result<(), i32> {
    // SAFETY: raw open/write/close on a NUL-terminated path and a live buffer.
    unsafe {
        let fd = libc::open(path.as_ptr(), libc::O_WRONLY | libc::O_CLOEXEC);
        if fd < 0 {
            return Err(errno());
        }
        let n = libc::write(fd, bytes.as_ptr().cast(), bytes.len());
        let result = if n == bytes.len() as isize {
            Ok(())
        } else {
            Err(errno())
        };
        libc::close(fd);
        result
    }
}

/// `ip link set lo up` in the new namespace (its loopback starts down).
fn loopback_up() -> Result<(), i32> {
    // SAFETY: raw socket/ioctl/close on a zeroed ifreq naming "lo".
    unsafe {
        let fd = libc::socket(libc::AF_INET, libc::SOCK_DGRAM | libc::SOCK_CLOEXEC, 0);
        if fd < 0 {
            return Err(errno());
        }
        let mut req: libc::ifreq = std::mem::zeroed();
        req.ifr_name[0] = b'l' as libc::c_char;
        req.ifr_name[1] = b'o' as libc::c_char;
        let mut result = Ok(());
        if libc::ioctl(fd, libc::SIOCGIFFLAGS as _, &mut req) < 0 {
            result = Err(errno());
        } else {
            req.ifr_ifru.ifru_flags |= (libc::IFF_UP | libc::IFF_RUNNING) as libc::c_short;
            if libc::ioctl(fd, libc::SIOCSIFFLAGS as _, &req) < 0 {
                result = Err(errno());
            }
        }
        libc::close(fd);
        result
    }
}

/// Sends six bytes, with `fd` attached when it is not -1. Raw system calls only.
fn send_message(to: RawFd, data: [u8; 6], fd: RawFd) -> bool {
    let mut data = data;
    let mut control = ControlBuffer([0; 64]);
    let mut iov = libc::iovec {
        iov_base: data.as_mut_ptr().cast(),
        iov_len: data.len(),
    };
    // SAFETY: msghdr on live stack buffers; the CMSG_* helpers write inside `control`.
    unsafe {
        let mut msg: libc::msghdr = std::mem::zeroed();
        msg.msg_iov = &mut iov;
        msg.msg_iovlen = 1;
        if fd >= 0 {
            let space = libc::CMSG_SPACE(std::mem::size_of::<RawFd>() as u32) as usize;
            msg.msg_control = control.0.as_mut_ptr().cast();
            msg.msg_controllen = space as _;
            let cmsg = libc::CMSG_FIRSTHDR(&msg);
            (*cmsg).cmsg_level = libc::SOL_SOCKET;
            (*cmsg).cmsg_type = libc::SCM_RIGHTS;
            (*cmsg).cmsg_len = libc::CMSG_LEN(std::mem::size_of::<RawFd>() as u32) as _;
            std::ptr::write_unaligned(libc::CMSG_DATA(cmsg).cast::<RawFd>(), fd);
        }
        libc::sendmsg(to, &msg, libc::MSG_NOSIGNAL) == data.len() as isize
    }
}
