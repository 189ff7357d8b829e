//! A live viewer's address, checked before a batch starts: a URL that is not a Rerun proxy
//! address, or one where nothing listens, is an error up front instead of a recording that
//! silently goes nowhere or a batch that waits forever for its last flush.

use std::net::{TcpStream, ToSocketAddrs};
use std::time::Duration;

use rerun::external::re_uri;

use crate::RecorderError;

/// How long [`check_viewer`] waits for the viewer to accept a connection, and how long a
/// streamed recording waits for its last flush to reach it.
pub const VIEWER_TIMEOUT: Duration = Duration::from_secs(5);

/// The host and port of Rerun proxy URL `url` (`rerun+http://127.0.0.1:9876/proxy`).
pub fn viewer_address(url: &str) -> Result<(String, u16), RecorderError> {
    let bad = |why: String| RecorderError::Viewer { url: url.to_string(), message: why };
    match url.parse::<re_uri::RedapUri>() {
        Ok(re_uri::RedapUri::Proxy(uri)) => Ok((uri.origin.format_host(), uri.origin.port)),
        Ok(_) => Err(bad("not a viewer's proxy address (expected rerun+http://HOST:PORT/proxy)".into())),
        Err(e) => Err(bad(format!("not a Rerun URL ({e}); expected rerun+http://HOST:PORT/proxy"))),
    }
}

/// Checks that `url` is a Rerun proxy URL and that something accepts connections there
/// within `timeout`.
pub fn check_viewer(url: &str, timeout: Duration) -> Result<(), RecorderError> {
    let (host, port) = viewer_address(url)?;
    let bad = |why: String| RecorderError::Viewer { url: url.to_string(), message: why };
    let host_for_lookup = host.trim_start_matches('[').trim_end_matches(']').to_string();
    let addrs: Vec<_> = (host_for_lookup.as_str(), port).to_socket_addrs().map_err(|e| bad(format!("cannot resolve {host}: {e}")))?.collect();
    let mut last = None;
    for addr in &addrs {
        match TcpStream::connect_timeout(addr, timeout) {
            Ok(_) => return Ok(()),
            Err(e) => last = Some(e),
        }
    }
    let why = match last {
        Some(e) if e.kind() == std::io::ErrorKind::TimedOut => format!("no answer from {host}:{port} within {} s", timeout.as_secs()),
        Some(e) => format!("no viewer is listening at {host}:{port} ({e})"),
        None => format!("{host} resolves to no address"),
    };
    Err(bad(format!("{why}; start the viewer first (`rerun`), or record to a file with --rrd")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn proxy_urls_parse_and_other_text_is_refused() {
        assert_eq!(viewer_address("rerun+http://127.0.0.1:9876/proxy").expect("a proxy url"), ("127.0.0.1".to_string(), 9876));
        let e = viewer_address("notaurl").expect_err("not a url").to_string();
        assert!(e.starts_with("--connect notaurl: not a Rerun URL"), "{e}");
    }

    #[test]
    fn a_port_where_nothing_listens_is_refused_quickly_and_a_listener_is_accepted() {
        // Bind, note the port, close: nothing listens there any more.
        let port = std::net::TcpListener::bind("127.0.0.1:0").and_then(|l| l.local_addr()).expect("a free port").port();
        let started = std::time::Instant::now();
        let e = check_viewer(&format!("rerun+http://127.0.0.1:{port}/proxy"), VIEWER_TIMEOUT).expect_err("nothing listens").to_string();
        assert!(e.contains(&format!("no viewer is listening at 127.0.0.1:{port}")), "{e}");
        assert!(started.elapsed() < VIEWER_TIMEOUT, "took {:?}", started.elapsed());
        let listener = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
        let port = listener.local_addr().expect("addr").port();
        check_viewer(&format!("rerun+http://127.0.0.1:{port}/proxy"), VIEWER_TIMEOUT).expect("a listener accepts");
    }
}
