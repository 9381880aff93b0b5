//! Fault injection with a fake TraCI server (an extra to the real-SUMO tests): bad versions,
//! truncated and malformed replies, dropped connections and silence give clear errors, fast.

use std::time::{Duration, Instant};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use traco_sumo::traci::{TraciClient, TraciError};

/// Reads one request message.
async fn read_request(s: &mut TcpStream) -> Vec<u8> {
    let mut len = [0u8; 4];
    s.read_exact(&mut len).await.unwrap();
    let mut body = vec![0; u32::from_be_bytes(len) as usize - 4];
    s.read_exact(&mut body).await.unwrap();
    body
}

fn framed(body: &[u8]) -> Vec<u8> {
    let mut m = ((body.len() + 4) as u32).to_be_bytes().to_vec();
    m.extend_from_slice(body);
    m
}

fn version_reply(api: i32) -> Vec<u8> {
    let name = b"FakeSUMO";
    let mut body = vec![7, 0x00, 0x00, 0, 0, 0, 0];
    body.push((2 + 4 + 4 + name.len()) as u8);
    body.push(0x00);
    body.extend(api.to_be_bytes());
    body.extend((name.len() as i32).to_be_bytes());
    body.extend(name);
    framed(&body)
}

/// A server that answers getVersion with `api`, then runs `then` on the socket.
async fn serve<F, Fut>(api: i32, then: F) -> std::net::SocketAddr
where
    F: FnOnce(TcpStream) -> Fut + Send + 'static,
    Fut: std::future::Future<Output = ()> + Send,
{
    let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    tokio::spawn(async move {
        let (mut s, _) = listener.accept().await.unwrap();
        read_request(&mut s).await;
        s.write_all(&version_reply(api)).await.unwrap();
        then(s).await;
    });
    addr
}

#[tokio::test]
async fn unknown_api_versions_are_refused_by_name_and_newer_known_ones_accepted() {
    let addr = serve(19, |_| async {}).await;
    let err = TraciClient::connect(addr, Duration::from_secs(2))
        .await
        .unwrap_err();
    assert!(
        matches!(err, TraciError::UnsupportedApiVersion { version: 19, .. }),
        "{err}"
    );
    assert!(err.to_string().contains("19") && err.to_string().contains("FakeSUMO"));

    for api in [21, 22] {
        let addr = serve(api, |_| async {}).await;
        let client = TraciClient::connect(addr, Duration::from_secs(2))
            .await
            .unwrap();
        assert_eq!(client.version().api, api);
    }
}

#[tokio::test]
async fn a_truncated_reply_then_close_is_connection_lost() {
    let addr = serve(20, |mut s| async move {
        read_request(&mut s).await;
        // Claims 30 bytes, sends 10, hangs up.
        let mut m = 30u32.to_be_bytes().to_vec();
        m.extend([7, 0x02, 0, 0, 0, 0]);
        s.write_all(&m).await.unwrap();
    })
    .await;
    let mut c = TraciClient::connect(addr, Duration::from_secs(5))
        .await
        .unwrap();
    let start = Instant::now();
    let err = c.simulation_step().await.unwrap_err();
    assert!(err.is_connection_lost(), "{err}");
    assert!(err.to_string().contains("middle of a reply"), "{err}");
    assert!(start.elapsed() < Duration::from_secs(2));
}

#[tokio::test]
async fn a_malformed_reply_is_a_protocol_error() {
    let addr = serve(20, |mut s| async move {
        read_request(&mut s).await;
        // A status for the wrong command (0xc4 instead of simulationStep 0x02).
        s.write_all(&framed(&[7, 0xc4, 0, 0, 0, 0, 0]))
            .await
            .unwrap();
        read_request(&mut s).await;
        // A status with an unknown result code.
        s.write_all(&framed(&[7, 0x02, 0x42, 0, 0, 0, 0]))
            .await
            .unwrap();
        read_request(&mut s).await;
        // A step reply whose block count promises more than there is.
        s.write_all(&framed(&[7, 0x02, 0, 0, 0, 0, 0, 0, 0, 0, 3]))
            .await
            .unwrap();
    })
    .await;
    let mut c = TraciClient::connect(addr, Duration::from_secs(5))
        .await
        .unwrap();
    for expected in ["0xc4", "result code 0x42", "incomplete"] {
        let err = c.simulation_step().await.unwrap_err();
        assert!(matches!(err, TraciError::Protocol { .. }), "{err}");
        assert!(err.to_string().contains(expected), "{err} lacks {expected}");
        assert!(!err.is_connection_lost());
    }
}

#[tokio::test]
async fn a_dropped_connection_is_connection_lost() {
    let addr = serve(20, |mut s| async move {
        read_request(&mut s).await;
        drop(s);
    })
    .await;
    let mut c = TraciClient::connect(addr, Duration::from_secs(5))
        .await
        .unwrap();
    let err = c.simulation_time().await.unwrap_err();
    assert!(matches!(err, TraciError::ConnectionLost { .. }), "{err}");
}

#[tokio::test]
async fn a_silent_server_times_out() {
    let addr = serve(20, |mut s| async move {
        read_request(&mut s).await;
        tokio::time::sleep(Duration::from_secs(10)).await;
    })
    .await;
    let mut c = TraciClient::connect(addr, Duration::from_millis(300))
        .await
        .unwrap();
    let start = Instant::now();
    let err = c.simulation_step().await.unwrap_err();
    assert!(matches!(err, TraciError::Timeout { .. }), "{err}");
    assert!(start.elapsed() < Duration::from_secs(2));
}

#[tokio::test]
async fn an_absurd_length_is_refused_without_allocating() {
    let addr = serve(20, |mut s| async move {
        read_request(&mut s).await;
        s.write_all(&u32::MAX.to_be_bytes()).await.unwrap();
        tokio::time::sleep(Duration::from_secs(2)).await;
    })
    .await;
    let mut c = TraciClient::connect(addr, Duration::from_secs(5))
        .await
        .unwrap();
    let err = c.simulation_step().await.unwrap_err();
    assert!(err.to_string().contains("exceeds the limit"), "{err}");
}
