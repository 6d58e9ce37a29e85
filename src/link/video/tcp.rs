//! The tokio edge of the video link: a TCP connection to the drone's port 5555, read into a
//! [`VideoReceiver`], its frames and events handed to the consumer through a channel; a connect time-out,
//! and a reconnection a second after a drop (as node-ar-drone waits), the receiver restarted so the next
//! frame shown is an IDR. It runs on its own task: a stalled or endless stream never reaches the control
//! loop, which only ever takes what is in the channel.

use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use tokio::io::AsyncReadExt as _;

use super::{VideoItem, VideoReceiver, VideoStats};

/// What the connection reports.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum VideoLinkItem {
    /// Connected to the drone's video port.
    Connected,
    /// The connection ended or could not be made: why; a new attempt follows after [`RECONNECT_AFTER`].
    Lost(String),
    /// A frame or an event from the stream.
    Video(VideoItem),
    /// No byte for [`STALL_AFTER`] on an open connection (reported once per stall).
    Stalled,
    /// The counts, after each read (when the channel has room) and at a stall.
    Stats(VideoStats),
}

/// How long a connection is waited for.
pub const CONNECT_TIMEOUT: Duration = Duration::from_secs(2);
/// The pause before connecting again after a drop (node-ar-drone's 1 s).
pub const RECONNECT_AFTER: Duration = Duration::from_secs(1);
/// Silence on an open connection that is reported as a stall.
pub const STALL_AFTER: Duration = Duration::from_secs(2);

/// The video link's task: connects to `addr`, reads, reconnects, until `stop` is set or the receiving end
/// of `tx` is gone. `tx` is bounded: when it is full a frame is dropped here, not queued, and the P frames
/// after it until the next IDR, so that what the consumer gets always decodes.
pub async fn run(
    addr: SocketAddr,
    tx: tokio::sync::mpsc::Sender<VideoLinkItem>,
    stop: Arc<AtomicBool>,
) {
    let mut rx = VideoReceiver::new();
    let mut buf = vec![0u8; 64 * 1024];
    while !stop.load(Ordering::Relaxed) && !tx.is_closed() {
        let stream =
            tokio::time::timeout(CONNECT_TIMEOUT, tokio::net::TcpStream::connect(addr)).await;
        let mut stream = match stream {
            Ok(Ok(s)) => s,
            Ok(Err(e)) => {
                let _ = tx
                    .send(VideoLinkItem::Lost(format!("video {addr}: {e}")))
                    .await;
                tokio::time::sleep(RECONNECT_AFTER).await;
                continue;
            }
            Err(_) => {
                let _ = tx
                    .send(VideoLinkItem::Lost(format!(
                        "video {addr}: no connection within {} s",
                        CONNECT_TIMEOUT.as_secs()
                    )))
                    .await;
                tokio::time::sleep(RECONNECT_AFTER).await;
                continue;
            }
        };
        let _ = tx.send(VideoLinkItem::Connected).await;
        rx.restart();
        let (mut stalled, mut broken) = (false, false);
        let why = loop {
            if stop.load(Ordering::Relaxed) || tx.is_closed() {
                return;
            }
            match tokio::time::timeout(STALL_AFTER, stream.read(&mut buf)).await {
                Err(_) => {
                    if !stalled {
                        stalled = true;
                        // The counts a full channel refused after the last reads, then the stall.
                        let _ = tx.send(VideoLinkItem::Stats(rx.stats)).await;
                        let _ = tx.send(VideoLinkItem::Stalled).await;
                    }
                }
                Ok(Ok(0)) => break format!("video {addr}: the drone closed the connection"),
                Ok(Err(e)) => break format!("video {addr}: {e}"),
                Ok(Ok(n)) => {
                    stalled = false;
                    rx.push(&buf[..n]);
                    while let Some(item) = rx.poll() {
                        // Frames go only if there is room (latest wins downstream); events always.
                        match item {
                            VideoItem::Frame(ref au) => {
                                // A frame dropped breaks the P frames after it: they wait for an IDR.
                                if broken && !au.keyframe {
                                    continue;
                                }
                                broken = tx.try_send(VideoLinkItem::Video(item)).is_err();
                            }
                            VideoItem::Event(_) => {
                                let _ = tx.send(VideoLinkItem::Video(item)).await;
                            }
                        }
                    }
                    let _ = tx.try_send(VideoLinkItem::Stats(rx.stats));
                }
            }
        };
        let _ = tx.send(VideoLinkItem::Lost(why)).await;
        tokio::time::sleep(RECONNECT_AFTER).await;
    }
}
