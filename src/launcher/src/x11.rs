//! Whether an X server (a private Xvfb) accepts clients yet: Xvfb reports its display number
//! through -displayfd, and the launcher and the tests wait for a completed connection set-up
//! before they start a program on it.

use std::io::{Read, Write};
use std::os::linux::net::SocketAddrExt;
use std::os::unix::net::{SocketAddr, UnixStream};
use std::time::{Duration, Instant};

/// Polls (every 50 ms, up to `limit`) until the server on `display` (":N") answers an X11
/// connection set-up with success; else the last thing that went wrong.
pub fn wait_ready(display: &str, limit: Duration) -> Result<(), String> {
    let n = display.strip_prefix(':').ok_or_else(|| format!("not a local display: {display}"))?;
    let start = Instant::now();
    loop {
        let e = match setup(n) {
            Ok(()) => return Ok(()),
            Err(e) => e,
        };
        if start.elapsed() > limit {
            return Err(format!("display {display}: {e}"));
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// One X11 connection set-up on display `n`'s local socket (the abstract one, which Xlib
/// tries first, then the file), without authorisation: Ok when the server answers success,
/// else what it said (a refusal carries the server's reason).
pub fn setup(n: &str) -> Result<(), String> {
    let path = format!("/tmp/.X11-unix/X{n}");
    let stream = SocketAddr::from_abstract_name(path.as_bytes())
        .and_then(|a| UnixStream::connect_addr(&a))
        .or_else(|_| UnixStream::connect(&path));
    let mut s = stream.map_err(|e| format!("cannot connect to {path}: {e}"))?;
    let io = |e: std::io::Error| format!("connection set-up on {path}: {e}");
    s.set_read_timeout(Some(Duration::from_secs(2))).map_err(io)?;
    // Byte order 'l' (little-endian), protocol 11.0, no authorisation name or data.
    s.write_all(&[b'l', 0, 11, 0, 0, 0, 0, 0, 0, 0, 0, 0]).map_err(io)?;
    let mut head = [0u8; 8];
    s.read_exact(&mut head).map_err(io)?;
    match head[0] {
        1 => Ok(()),
        0 => {
            let mut reason = vec![0u8; head[1] as usize];
            let _ = s.read_exact(&mut reason);
            Err(format!("the server refused: {}", String::from_utf8_lossy(&reason).trim_end()))
        }
        _ => Err("the server asks for authorisation".into()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_server_is_an_error_naming_the_socket() {
        // Display numbers this high are never allocated by -displayfd scans from 0.
        let e = setup("65000").unwrap_err();
        assert!(e.contains("/tmp/.X11-unix/X65000"), "{e}");
        assert!(wait_ready(":65000", Duration::ZERO).is_err());
    }
}
