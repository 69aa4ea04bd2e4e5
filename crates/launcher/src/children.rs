//! The node processes of a run: starting them, reaping them, and naming the one to blame when
//! the run fails (a death by signal, a stopped process, a stall of the launcher itself).

use adcs_node_common as common;
use std::os::unix::process::ExitStatusExt;
use std::path::PathBuf;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use crate::Monitor;

/// One started node process.
pub(crate) struct Node {
    pub(crate) label: String,
    pub(crate) child: Child,
    pub(crate) status: Option<ExitStatus>,
    /// A wheel node: its death is not fatal (the plant records the wheel lost).
    wheel: bool,
}

/// How a process ended, in words.
pub(crate) fn describe(status: &ExitStatus) -> String {
    match (status.code(), status.signal()) {
        (Some(c), _) => format!("exited with code {c}"),
        (None, Some(sig)) => format!("was killed by signal {sig}"),
        _ => "ended".to_string(),
    }
}

/// Whether process `pid` is stopped (`kill -STOP`, a debugger): state `T` or `t` in
/// `/proc/<pid>/stat`.
fn is_stopped(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|stat| {
        stat.rfind(')')
            .and_then(|i| stat[i + 1..].split_whitespace().next())
            .is_some_and(|state| state == "T" || state == "t")
    })
}

/// How the report of the launcher's own stall starts.
const OWN_STALL: &str = "the launcher";

/// Notes a stall of the launcher itself: more than `watchdog` since `last_tick`, the previous
/// call (the loop calls this at least every poll). Every node that waited for the launcher gave
/// up meanwhile, so the launcher's stall goes first in the report (ahead of their error exits,
/// and of a node killed by a signal seen at the same time); reported once.
pub(crate) fn note_own_stall(
    children: &mut Children<'_>,
    last_tick: &mut Instant,
    watchdog: Duration,
) {
    let now = Instant::now();
    let gap = now.duration_since(*last_tick);
    *last_tick = now;
    if gap > watchdog
        && !children
            .failures
            .iter()
            .any(|(_, t)| t.starts_with(OWN_STALL))
    {
        children.failures.insert(
            0,
            (
                0,
                format!(
                    "{OWN_STALL} (pid {}) was stopped for {:.1} s, past the {} s watchdog: \
                     the nodes that waited for it gave up",
                    std::process::id(),
                    gap.as_secs_f64(),
                    watchdog.as_secs_f64()
                ),
            ),
        );
    }
}

/// Whether some child of this process has ended and is not yet reaped (one system call, no
/// reaping: `Children::check` reaps and names it).
pub(crate) fn a_child_ended() -> bool {
    // SAFETY: `siginfo_t` is plain data; waitid writes it and only peeks (WNOWAIT).
    unsafe {
        let mut info: libc::siginfo_t = std::mem::zeroed();
        let r = libc::waitid(
            libc::P_ALL,
            0,
            &mut info,
            libc::WEXITED | libc::WNOHANG | libc::WNOWAIT,
        );
        r == 0 && info.si_pid() != 0
    }
}

/// The node processes of a run and what went wrong with them.
pub(crate) struct Children<'m> {
    /// Where the `adcs-*` node binaries are.
    pub(crate) dir: PathBuf,
    /// Every node's arguments: the run id and the watchdog.
    pub(crate) run_args: Vec<String>,
    /// The scenario file and seed, for every node but the Rust wheels (they get their
    /// configuration instead: `adcs-wheel --config`).
    pub(crate) scenario_args: Vec<String>,
    /// The output directory's lock: kept open (not close-on-exec) in every child.
    pub(crate) lock_fd: std::os::fd::RawFd,
    /// `--wait`, set as [`adcs_bus::WAIT_ENV`] in every child.
    pub(crate) wait: adcs_bus::WaitStrategy,
    pub(crate) nodes: Vec<Node>,
    /// `(rank, text)` of every failed child: 0 killed by a signal, 1 error exit, 2 killed by
    /// the launcher after the grace period.
    pub(crate) failures: Vec<(u8, String)>,
    /// Wheel nodes that died or failed while the run went on without them.
    pub(crate) wheel_losses: Vec<String>,
    /// Indexes in `failures` of the wheels that exited before step 0 completed: named
    /// first, unless a stopped node explains them (they timed out waiting for it).
    pub(crate) early_wheel_failures: Vec<usize>,
    /// Step 0 has completed: every node has passed its start-up barriers. A wheel that
    /// dies before that fails the run (named first) instead of being lost: the others'
    /// barriers count its ports and would wait for it until the watchdog.
    pub(crate) started: bool,
    /// Wheel name → command started instead of `adcs-wheel` (`--wheel-exec`, `--exec`).
    pub(crate) wheel_exec: std::collections::BTreeMap<String, String>,
    /// Told of the steps and of the warnings.
    pub(crate) monitor: &'m mut dyn Monitor,
}

impl Children<'_> {
    /// The process of `program`; a wheel with a `--wheel-exec` command runs that command
    /// instead, as `sh -c 'CMD "$@"' sh ARGS…` (the arguments appended, unquoted by the shell).
    fn command_for(&self, program: &str, extra: &[String]) -> (Command, String) {
        let exec = (program == "adcs-wheel")
            .then(|| extra.iter().position(|a| a == "--wheel"))
            .flatten()
            .and_then(|i| extra.get(i + 1))
            .and_then(|name| self.wheel_exec.get(name));
        match exec {
            Some(cmd) => {
                let mut c = Command::new("sh");
                c.arg("-c")
                    .arg(format!("{cmd} \"$@\""))
                    .arg("sh")
                    .env("ADCS_BIN_DIR", &self.dir);
                (c, format!("sh -c {cmd:?}"))
            }
            None => {
                let path = self.dir.join(program);
                let shown = path.display().to_string();
                (Command::new(path), shown)
            }
        }
    }

    /// Starts the process of wheel `config` (a hot-plugged one with `live` = its axis and
    /// id, as text). `adcs-wheel` gets its configuration (JSON) and no scenario; a
    /// `--wheel-exec` command gets the scenario, the wheel's name (and axis and id when
    /// hot-plugged) and the configuration too.
    pub(crate) fn spawn_wheel(
        &mut self,
        config: &adcs_scenario::nodes::WheelNodeConfig,
        live: Option<(&str, u32)>,
    ) -> Result<(), String> {
        let name = config.wheel.name.clone();
        let mut extra = vec!["--wheel".to_string(), name.clone()];
        let external = self.wheel_exec.contains_key(&name);
        if external && let Some((axis, id)) = live {
            extra.extend([
                "--axis".to_string(),
                axis.to_string(),
                "--id".to_string(),
                id.to_string(),
            ]);
        }
        extra.extend(["--config".to_string(), config.to_json()]);
        self.spawn_with(
            "adcs-wheel",
            &common::wheel_node_name(&name),
            &extra,
            external,
        )
    }

    /// Starts `program` (a node binary) labelled `label`, with the scenario.
    pub(crate) fn spawn(
        &mut self,
        program: &str,
        label: &str,
        extra: &[String],
    ) -> Result<(), String> {
        self.spawn_with(program, label, extra, true)
    }

    fn spawn_with(
        &mut self,
        program: &str,
        label: &str,
        extra: &[String],
        with_scenario: bool,
    ) -> Result<(), String> {
        use std::os::unix::process::CommandExt;
        let launcher = std::process::id();
        let lock_fd = self.lock_fd;
        let (mut command, shown) = self.command_for(program, extra);
        command.args(&self.run_args);
        if with_scenario {
            command.args(&self.scenario_args);
        }
        command
            .env(adcs_bus::WAIT_ENV, self.wait.name())
            .args(extra)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::inherit());
        // SAFETY: only async-signal-safe calls between fork and exec (prctl, getppid,
        // fcntl, _exit), no allocation.
        unsafe {
            command.pre_exec(move || {
                // A killed launcher takes its nodes down (SIGTERM: they stop cleanly and the
                // recorder finalises its file) instead of leaving orphans that go on writing.
                libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM);
                // The launcher may have died before the prctl: then we are already orphaned.
                if libc::getppid() != launcher as libc::pid_t {
                    libc::_exit(i32::from(common::EXIT_TERMINATED));
                }
                // Share the output directory's lock: it is released when the last process
                // of the run ends, so a new run cannot start into a directory still written.
                if lock_fd >= 0 {
                    libc::fcntl(lock_fd, libc::F_SETFD, 0);
                }
                Ok(())
            });
        }
        let child = command
            .spawn()
            .map_err(|e| format!("starting {shown}: {e}"))?;
        self.nodes.push(Node {
            label: label.to_string(),
            wheel: program == "adcs-wheel",
            child,
            status: None,
        });
        Ok(())
    }

    /// Reaps the children that ended; returns whether one failed (see `failures`).
    pub(crate) fn check(&mut self, terminated: bool) -> bool {
        for n in &mut self.nodes {
            if n.status.is_none()
                && let Ok(Some(status)) = n.child.try_wait()
            {
                n.status = Some(status);
                let stopped_on_signal_request =
                    terminated && status.code() == Some(i32::from(common::EXIT_TERMINATED));
                if !status.success() && !stopped_on_signal_request {
                    // A death by signal is the cause; an error exit is usually a consequence.
                    let rank = if status.signal().is_some() { 0 } else { 1 };
                    let text = format!(
                        "node {} (pid {}) {}",
                        n.label,
                        n.child.id(),
                        describe(&status)
                    );
                    if n.wheel && !terminated && self.started {
                        // A wheel may die: the run goes on, its rotor unpowered.
                        self.monitor
                            .warning(&format!("{text}; the run continues without it"));
                        self.wheel_losses.push(text);
                    } else if n.wheel && !terminated {
                        self.early_wheel_failures.push(self.failures.len());
                        self.failures.push((
                            0,
                            format!(
                                "{text} before the run completed step 0 (a wheel that \
                                 cannot start fails the run: check its command and its \
                                 messages above)"
                            ),
                        ));
                    } else {
                        self.failures.push((rank, text));
                    }
                }
            }
        }
        !self.failures.is_empty()
    }

    /// Passes a stop request (SIGINT or SIGTERM to the launcher) on to every child still
    /// running, as SIGTERM: a Ctrl-C in a terminal reaches the whole process group anyway,
    /// but `kill -INT <launcher>` from a script or a scheduler reaches only the launcher.
    /// Each node then leaves its loop cleanly; the recorder finalises the recording.
    pub(crate) fn terminate(&mut self) {
        self.terminate_all_but("");
    }

    /// [`Self::terminate`] for every child but the one labelled `spared`.
    pub(crate) fn terminate_all_but(&mut self, spared: &str) {
        for n in &mut self.nodes {
            if n.status.is_none()
                && n.label != spared
                && let Ok(pid) = libc::pid_t::try_from(n.child.id())
            {
                // SAFETY: `kill` has no memory effects; `pid` is our own unreaped child (it
                // cannot have been recycled: we have not waited on it yet).
                unsafe {
                    libc::kill(pid, libc::SIGTERM);
                }
            }
        }
    }

    /// Names every child that is stopped (alive but not scheduled) as the cause of a failure:
    /// the others failed waiting for it. Ranked before everything else.
    pub(crate) fn blame_stopped(&mut self, watchdog: Duration) {
        let before = self.failures.len();
        for n in &self.nodes {
            if n.status.is_none() && is_stopped(n.child.id()) {
                self.failures.push((
                    0,
                    format!(
                        "node {} (pid {}) is stopped (alive, not running) and made no \
                         progress within the {} s watchdog",
                        n.label,
                        n.child.id(),
                        watchdog.as_secs_f64()
                    ),
                ));
            }
        }
        if self.failures.len() > before {
            // A wheel that timed out in its first step while a peer was stopped is a
            // consequence of the stop, not a wheel that cannot start.
            for &i in &self.early_wheel_failures {
                if let Some(f) = self.failures.get_mut(i) {
                    f.0 = 1;
                }
            }
        }
    }

    /// Waits up to `limit` for the child labelled `label` to end (a wheel leaving before a
    /// process of the same name starts); `false` if it is still running.
    pub(crate) fn wait_for_exit_of(&mut self, label: &str, limit: Duration) -> bool {
        let start = Instant::now();
        loop {
            self.check(false);
            let running = self
                .nodes
                .iter()
                .any(|n| n.label == label && n.status.is_none());
            if !running {
                return true;
            }
            if start.elapsed() > limit {
                return false;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    fn all_ended(&self) -> bool {
        self.nodes.iter().all(|n| n.status.is_some())
    }

    /// Waits up to `grace` for every child to end; then (if they were not already asked)
    /// asks the rest to stop with SIGTERM and waits up to `grace` again, so that a recorder
    /// still waiting for a dead node finalises `run.mcap` instead of losing its last chunk;
    /// then kills and reaps the rest.
    pub(crate) fn finish(&mut self, grace: Duration, terminated: bool) {
        let start = Instant::now();
        while !self.all_ended() && start.elapsed() < grace {
            self.check(terminated);
            std::thread::sleep(Duration::from_millis(5));
        }
        self.check(terminated);
        if !terminated && !self.all_ended() {
            let asked: Vec<(String, u32)> = self
                .nodes
                .iter()
                .filter(|n| n.status.is_none())
                .map(|n| (n.label.clone(), n.child.id()))
                .collect();
            self.terminate();
            let start = Instant::now();
            while !self.all_ended() && start.elapsed() < grace {
                // `true`: a node's exit on this SIGTERM is not a failure of its own.
                self.check(true);
                std::thread::sleep(Duration::from_millis(5));
            }
            self.check(true);
            for (label, pid) in asked {
                if self
                    .nodes
                    .iter()
                    .any(|n| n.child.id() == pid && n.status.is_some())
                {
                    self.failures.push((
                        2,
                        format!(
                            "node {label} (pid {pid}) did not finish within {} s and was \
                             stopped (SIGTERM)",
                            grace.as_secs()
                        ),
                    ));
                }
            }
        }
        for n in &mut self.nodes {
            if n.status.is_none() {
                let _ = n.child.kill();
                n.status = n.child.wait().ok();
                self.failures.push((
                    2,
                    format!(
                        "node {} (pid {}) did not finish within {} s and was killed",
                        n.label,
                        n.child.id(),
                        grace.as_secs()
                    ),
                ));
            }
        }
    }

    /// Every failure, the most likely cause first.
    pub(crate) fn report(&mut self) -> Option<String> {
        self.failures.sort_by_key(|(rank, _)| *rank);
        let mut texts = self.failures.iter().map(|(_, t)| t.as_str());
        let first = texts.next()?;
        let rest: Vec<&str> = texts.collect();
        Some(if rest.is_empty() {
            first.to_string()
        } else {
            format!("{first}; then: {}", rest.join("; "))
        })
    }
}
