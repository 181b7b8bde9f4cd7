//! `analog panel`: starts the front panel's server, prints its address, opens the browser and
//! serves until Ctrl-C (the one signal handler of `signals.rs` sets the stop flag).

use super::args::PanelArgs;
use crate::error::Error;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::process::{Command, Stdio};

pub fn panel(a: &PanelArgs, env: &super::Env) -> Result<i32, Error> {
    let (file, compiled) = super::load(&a.patch, env)?;
    let pots = super::pots::fixed("--pot", &a.pots)?;
    let ip = a.bind.unwrap_or(IpAddr::V4(Ipv4Addr::LOCALHOST));
    if !ip.is_loopback() {
        errln!(
            "warning: --bind {ip}: the panel is reachable from other machines, and anyone who reaches it can change the patch file's pot settings"
        );
    }
    let panel = crate::panel::start(
        file,
        compiled,
        crate::panel::Options {
            patch: a.patch.clone(),
            compile: env.options(env.params()?),
            pots,
            addr: SocketAddr::new(ip, a.port),
        },
    )?;
    let url = format!("http://{}/", panel.addr());
    outln!("analog panel: {url} (Ctrl-C stops it)");
    let _ = crate::output::stdout::finish();
    if !a.no_open {
        open(&url);
    }
    let stop = super::signals::live();
    panel.run_until(&stop);
    errln!("panel stopped");
    Ok(super::signals::INTERRUPTED)
}

/// Opens `url` in the browser ($BROWSER, else xdg-open); a failure is a warning.
fn open(url: &str) {
    let browser = std::env::var("BROWSER")
        .ok()
        .filter(|b| !b.trim().is_empty())
        .unwrap_or_else(|| "xdg-open".into());
    let child = Command::new(&browser)
        .arg(url)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn();
    match child {
        Ok(mut child) => {
            let url = url.to_string();
            std::thread::spawn(move || match child.wait() {
                Ok(s) if s.success() => {}
                _ => errln!("warning: {browser} could not open the browser; open {url} yourself"),
            });
        }
        Err(e) => errln!("warning: cannot start {browser} ({e}); open {url} yourself"),
    }
}
