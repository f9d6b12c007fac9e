//! Where the scene goes: an .rrd file (headless), a running viewer over gRPC,
//! or a viewer spawned from PATH. Live outputs are checked eagerly (a TCP
//! probe, then a bounded flush) so a missing viewer is a clear error within
//! seconds instead of a hang.

use std::net::{SocketAddr, TcpStream, ToSocketAddrs};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use rerun::external::re_uri::{ProxyUri, RedapUri};
use rerun::sink::{FileSink, GrpcSink, LogSink};
use rerun::{RecordingStream, RecordingStreamBuilder};

use super::RerunError;

/// A viewer to start: the executable (found on PATH unless given) and the
/// port it listens on.
#[derive(Debug, Clone, PartialEq)]
pub struct SpawnViewer {
    /// `None`: the `rerun` found on PATH.
    pub executable: Option<PathBuf>,
    pub port: u16,
}

impl Default for SpawnViewer {
    fn default() -> Self {
        Self { executable: None, port: rerun::DEFAULT_SERVER_PORT }
    }
}

/// The outputs of one recording; any combination of a file and one live viewer.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Outputs {
    /// Write an .rrd file here (no viewer, display or network needed).
    pub rrd: Option<PathBuf>,
    /// Stream to the viewer at this URL (`rerun+http://HOST:PORT/proxy`).
    pub connect: Option<String>,
    /// Start a viewer and stream to it.
    pub spawn: Option<SpawnViewer>,
}

impl Outputs {
    /// Whether any output is asked for.
    pub fn any(&self) -> bool {
        self.rrd.is_some() || self.connect.is_some() || self.spawn.is_some()
    }

    /// Whether a live viewer is among the outputs.
    pub fn is_live(&self) -> bool {
        self.connect.is_some() || self.spawn.is_some()
    }
}

/// Parse a viewer URL; it must be a `/proxy` endpoint.
pub fn parse_proxy_url(url: &str) -> Result<ProxyUri, RerunError> {
    let bad = |reason: String| RerunError::BadUrl { url: url.to_owned(), reason };
    match url.parse::<RedapUri>() {
        Ok(RedapUri::Proxy(uri)) => Ok(uri),
        Ok(_) => Err(bad("not a viewer address: it must end in /proxy".to_owned())),
        Err(err) => Err(bad(err.to_string())),
    }
}

/// Check that something accepts TCP connections at the viewer's host:port,
/// within `timeout` per resolved address.
pub fn probe_viewer(uri: &ProxyUri, timeout: Duration) -> Result<(), RerunError> {
    let url = uri.to_string();
    let host = uri.origin.format_host();
    let host = host.trim_start_matches('[').trim_end_matches(']');
    let addrs: Vec<SocketAddr> = (host, uri.origin.port)
        .to_socket_addrs()
        .map_err(|err| RerunError::NoViewer { url: url.clone(), reason: format!("cannot resolve the host: {err}") })?
        .collect();
    let mut last_error = None;
    for addr in &addrs {
        match TcpStream::connect_timeout(addr, timeout) {
            Ok(_) => return Ok(()),
            Err(err) => last_error = Some(err),
        }
    }
    let reason = match last_error {
        Some(err) => format!("nothing answers at {} ({err})", addrs.iter().map(ToString::to_string).collect::<Vec<_>>().join(", ")),
        None => "the host has no address".to_owned(),
    };
    Err(RerunError::NoViewer { url, reason })
}

/// The first executable named `name` in the directories of `path_var` (a PATH value).
pub fn find_executable(name: &str, path_var: &std::ffi::OsStr) -> Option<PathBuf> {
    std::env::split_paths(path_var).map(|dir| dir.join(name)).find(|candidate| is_executable(candidate))
}

fn is_executable(path: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        path.metadata().is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
    }
    #[cfg(not(unix))]
    {
        path.is_file() || path.with_extension("exe").is_file()
    }
}

/// Start the viewer and return the URL to stream to.
fn spawn_viewer(spawn: &SpawnViewer) -> Result<String, RerunError> {
    let executable = match &spawn.executable {
        Some(path) => path.clone(),
        None => {
            let path_var = std::env::var_os("PATH").unwrap_or_default();
            find_executable("rerun", &path_var).ok_or(RerunError::ViewerNotOnPath)?
        }
    };
    let opts = rerun::SpawnOptions {
        port: spawn.port,
        wait_for_bind: true,
        executable_path: Some(executable.to_string_lossy().into_owned()),
        hide_welcome_screen: true,
        ..Default::default()
    };
    let info = rerun::spawn(&opts).map_err(|err| RerunError::Spawn(err.to_string().lines().next().unwrap_or("").to_owned()))?;
    Ok(format!("rerun+http://127.0.0.1:{}/proxy", info.port))
}

/// Open a recording stream to `outputs`. `RERUN=off` is ignored on purpose:
/// an output asked for on the command line is always written.
///
/// Live outputs are probed before the stream is built; the caller checks the
/// connection with [`check_live`] after logging the first data.
pub fn open_stream(outputs: &Outputs, builder: RecordingStreamBuilder, timeout: Duration) -> Result<RecordingStream, RerunError> {
    if !outputs.any() {
        return Err(RerunError::NoOutput);
    }
    if outputs.connect.is_some() && outputs.spawn.is_some() {
        return Err(RerunError::BadUrl { url: String::new(), reason: "--connect and --spawn exclude each other".to_owned() });
    }
    let live_url = match (&outputs.connect, &outputs.spawn) {
        (Some(url), _) => Some(url.clone()),
        (None, Some(spawn)) => Some(spawn_viewer(spawn)?),
        (None, None) => None,
    };
    let mut sinks: Vec<Box<dyn LogSink>> = Vec::new();
    if let Some(url) = &live_url {
        let uri = parse_proxy_url(url)?;
        probe_viewer(&uri, timeout)?;
        sinks.push(Box::new(GrpcSink::new(uri)));
    }
    if let Some(path) = &outputs.rrd {
        let sink = FileSink::new(path).map_err(|err| RerunError::File { path: path.clone(), reason: err.to_string() })?;
        sinks.push(Box::new(sink));
    }
    Ok(builder.enabled(true).set_sinks(sinks)?)
}

/// Flush the stream within `timeout`: for a live viewer this proves the
/// gRPC connection works (an error names the URL).
pub fn check_live(rec: &RecordingStream, what: &str, timeout: Duration) -> Result<(), RerunError> {
    let started = Instant::now();
    rec.flush_with_timeout(timeout)
        .map_err(|err| RerunError::NoViewer { url: what.to_owned(), reason: format!("no flush within {:.1} s: {err}", started.elapsed().as_secs_f64()) })
}
