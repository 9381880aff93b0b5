//! SUMO's TraCI port is out of reach of other hosts: no SUMO started by us listens on an
//! address other than loopback, not even in the window before our client connects (when
//! SUMO 1.15 listens on 0.0.0.0). And where the platform forbids private network
//! namespaces, SUMO still runs, with one warning.
mod common;

use common::Scenario;
use std::collections::BTreeSet;
use std::net::{IpAddr, Ipv4Addr, Ipv6Addr, SocketAddr, TcpStream};
use std::process::Command;
use std::time::{Duration, Instant};
use traco_sumo::traci::{Isolation, SumoProcess, TraciClient};

/// A listening TCP socket as the kernel lists it in `/proc/<pid>/net/tcp{,6}`.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
struct Listener {
    addr: IpAddr,
    port: u16,
    inode: u64,
}

/// LISTEN sockets of the network namespace `/proc/<proc>/net` shows (`self` for ours).
fn listeners(proc: &str) -> Vec<Listener> {
    let mut out = Vec::new();
    for file in ["tcp", "tcp6"] {
        let Ok(text) = std::fs::read_to_string(format!("/proc/{proc}/net/{file}")) else {
            continue;
        };
        for line in text.lines().skip(1) {
            let f: Vec<&str> = line.split_whitespace().collect();
            if f.len() < 10 || f[3] != "0A" {
                continue;
            }
            let (addr, port) = f[1].split_once(':').unwrap();
            let port = u16::from_str_radix(port, 16).unwrap();
            let addr = if addr.len() == 8 {
                // Four bytes in host (little-endian) order.
                let n = u32::from_str_radix(addr, 16).unwrap();
                IpAddr::V4(Ipv4Addr::from(n.swap_bytes()))
            } else {
                // Four 32-bit words, each in host order.
                let mut bytes = [0u8; 16];
                for w in 0..4 {
                    let n = u32::from_str_radix(&addr[w * 8..w * 8 + 8], 16).unwrap();
                    bytes[w * 4..w * 4 + 4].copy_from_slice(&n.to_le_bytes());
                }
                IpAddr::V6(Ipv6Addr::from(bytes))
            };
            out.push(Listener {
                addr,
                port,
                inode: f[9].parse().unwrap(),
            });
        }
    }
    out
}

/// The socket inodes a process holds open.
fn socket_inodes(pid: u32) -> BTreeSet<u64> {
    std::fs::read_dir(format!("/proc/{pid}/fd"))
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| std::fs::read_link(e.path()).ok())
        .filter_map(|l| {
            let l = l.to_string_lossy().into_owned();
            l.strip_prefix("socket:[")?.strip_suffix(']')?.parse().ok()
        })
        .collect()
}

/// This host's own addresses other than loopback (where another host would connect).
fn host_addresses() -> Vec<IpAddr> {
    let mut out = Vec::new();
    // SAFETY: getifaddrs/freeifaddrs on a list we own; each ifa_addr is checked for null.
    unsafe {
        let mut list: *mut libc::ifaddrs = std::ptr::null_mut();
        assert_eq!(libc::getifaddrs(&mut list), 0, "getifaddrs");
        let mut cur = list;
        while !cur.is_null() {
            let a = (*cur).ifa_addr;
            if !a.is_null() && (*a).sa_family as i32 == libc::AF_INET {
                let sin = &*(a as *const libc::sockaddr_in);
                let ip = Ipv4Addr::from(u32::from_be(sin.sin_addr.s_addr));
                if !ip.is_loopback() {
                    out.push(IpAddr::V4(ip));
                }
            }
            cur = (*cur).ifa_next;
        }
        libc::freeifaddrs(list);
    }
    out
}

/// Polls until SUMO (`pid`) listens on its TraCI port in its own network namespace.
fn wait_until_listening(pid: u32, port: u16) -> Listener {
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        let inodes = socket_inodes(pid);
        if let Some(l) = listeners(&pid.to_string())
            .into_iter()
            .find(|l| l.port == port && inodes.contains(&l.inode))
        {
            return l;
        }
        assert!(Instant::now() < deadline, "SUMO never listened on {port}");
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// The assertion of this file: none of `pid`'s listening sockets is visible in our network
/// namespace on an address other than loopback.
fn assert_listens_on_loopback_only(pid: u32) {
    let inodes = socket_inodes(pid);
    let exposed: Vec<Listener> = listeners("self")
        .into_iter()
        .filter(|l| inodes.contains(&l.inode) && !l.addr.is_loopback())
        .collect();
    assert!(
        exposed.is_empty(),
        "SUMO (pid {pid}) listens on {exposed:?}, reachable from other hosts"
    );
}

#[tokio::test]
async fn a_sumo_waiting_for_our_connection_listens_on_no_address_other_hosts_can_reach() {
    let sc = Scenario::new(200.0, 1, "");
    let mut sumo = SumoProcess::spawn(&sc.options(&[])).expect("SUMO starts");
    assert_eq!(sumo.isolation(), &Isolation::PrivateNetwork);
    let pid = sumo.pid();
    // The window the issue is about: SUMO listens (on 0.0.0.0 inside its namespace) and
    // nobody has connected yet.
    let inside = wait_until_listening(pid, sumo.port());
    assert!(
        inside.addr.is_unspecified(),
        "SUMO (1.15 and 1.28) listens on every interface: {inside:?}"
    );
    assert_listens_on_loopback_only(pid);
    // Nobody here reaches it, on this host's addresses or on our loopback.
    for ip in host_addresses()
        .into_iter()
        .chain([IpAddr::V4(Ipv4Addr::LOCALHOST)])
    {
        let addr = SocketAddr::new(ip, sumo.port());
        let attempt = TcpStream::connect_timeout(&addr, Duration::from_millis(500));
        assert!(attempt.is_err(), "connected to SUMO at {addr}");
    }
    // We do, through the socket the launcher holds.
    let stream = sumo.connect().await.expect("our client connects");
    assert!(stream.peer_addr().unwrap().ip().is_loopback());
}

#[tokio::test]
async fn sumo_runs_in_a_network_namespace_of_its_own() {
    let sc = Scenario::new(200.0, 1, "");
    let (a, b) = tokio::join!(sc.launch(&[]), sc.launch(&[]));
    let ns = |pid: &str| std::fs::read_link(format!("/proc/{pid}/ns/net")).unwrap();
    let (pa, pb) = (a.process().unwrap().pid(), b.process().unwrap().pid());
    assert_ne!(ns(&pa.to_string()), ns("self"));
    assert_ne!(ns(&pa.to_string()), ns(&pb.to_string()));
    assert_listens_on_loopback_only(pa);
    assert_listens_on_loopback_only(pb);
}

/// A platform that forbids namespaces: `unshare -r` with both namespace limits at 0 (a
/// user namespace may lower its own limits). The test binary runs itself there.
#[test]
fn where_namespaces_are_forbidden_sumo_runs_on_the_host_network_with_one_warning() {
    let probe = Command::new("unshare")
        .args(["-r", "true"])
        .status()
        .is_ok_and(|s| s.success());
    assert!(
        probe,
        "this test needs `unshare -r` (util-linux) to simulate a forbidding platform"
    );
    let exe = std::env::current_exe().unwrap();
    let out = Command::new("unshare")
        .args(["-r", "sh", "-c"])
        .arg(
            "echo 0 > /proc/sys/user/max_user_namespaces && \
             echo 0 > /proc/sys/user/max_net_namespaces && exec \"$0\" \"$@\"",
        )
        .arg(&exe)
        .args([
            "--exact",
            "forbidden_platform_child",
            "--ignored",
            "--nocapture",
            "--test-threads",
            "1",
        ])
        .env("TRACO_TEST_FORBIDDEN_PLATFORM", "1")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "child failed:\n{stdout}\n{stderr}");
    assert!(stdout.contains("1 passed"), "{stdout}");
    let warnings: Vec<&str> = stderr
        .lines()
        .filter(|l| l.contains("TraCI port is open on every interface"))
        .collect();
    assert_eq!(warnings.len(), 1, "want one warning line:\n{stderr}");
    assert!(
        warnings[0].contains("unshare") && warnings[0].contains("docs/reliability.md"),
        "{}",
        warnings[0]
    );
}

/// Run by the test above inside its forbidding namespace: two launches (one warning), both
/// working on the host network.
#[tokio::test]
#[ignore = "run by where_namespaces_are_forbidden_sumo_runs_on_the_host_network_with_one_warning"]
async fn forbidden_platform_child() {
    assert_eq!(
        std::env::var("TRACO_TEST_FORBIDDEN_PLATFORM").as_deref(),
        Ok("1")
    );
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_ansi(false)
        .init();
    let sc = Scenario::new(200.0, 1, "");
    for _ in 0..2 {
        let mut c: TraciClient = sc.launch(&[]).await;
        assert!(
            matches!(c.process().unwrap().isolation(), Isolation::HostNetwork { reason } if reason.contains("unshare")),
            "{:?}",
            c.process().unwrap().isolation()
        );
        c.simulation_step().await.unwrap();
    }
}
