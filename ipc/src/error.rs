//! The transport's errors: one enum, variants by cause, the iceoryx2 error kept as the source.
//! Callers match on variants (a swarm name in use is a usage error, a world that is gone is
//! not); nothing is told apart by its text.

/// An iceoryx2 error, kept whole as the source of an [`IpcError`].
pub type Source = Box<dyn std::error::Error + Send + Sync + 'static>;

/// What went wrong in the transport.
#[derive(Debug, thiserror::Error)]
pub enum IpcError {
    /// A swarm name that cannot be used.
    #[error(transparent)]
    BadName(#[from] crate::wire::service_names::SwarmNameError),
    /// A domain name that cannot be used, or a second domain for one process.
    #[error("{0}")]
    BadDomain(String),
    /// A live world already runs under this swarm name.
    #[error(
        "swarm '{swarm}' is already in use by a running world (pid {pid}); pick another --swarm name"
    )]
    WorldRunning {
        /// The swarm.
        swarm: String,
        /// The running world's process.
        pid: u32,
    },
    /// The services of a swarm exist and the processes holding them did not let go.
    #[error(
        "swarm '{swarm}' is still in use: its {service} service exists and the processes holding it did not exit ({holders})"
    )]
    SwarmInUse {
        /// The swarm.
        swarm: String,
        /// The service that exists.
        service: &'static str,
        /// Who holds the swarm, as far as iceoryx2 can tell.
        holders: String,
    },
    /// Another live agent holds this robot id.
    #[error("robot id {id} of swarm '{swarm}' is already taken by process {pid}")]
    IdTaken {
        /// The swarm.
        swarm: String,
        /// The robot id.
        id: u32,
        /// The process holding it.
        pid: u32,
    },
    /// The robot id is not one of the run's.
    #[error("robot id {id} is not in swarm '{swarm}' (its robots are 1..{robots})")]
    NotInRun {
        /// The swarm.
        swarm: String,
        /// The robot id asked for.
        id: u32,
        /// How many robots the run has.
        robots: usize,
    },
    /// A limit of the machine (open files) is too low for the run, and cannot be raised.
    #[error("{0}")]
    Limit(String),
    /// No world announced a run in time.
    #[error(
        "no world announced a run on swarm '{swarm}' within {waited_s:.1} s; start swarm-world first (as this user: another user's swarms, root's under sudo included, are out of reach)"
    )]
    NoWorld {
        /// The swarm.
        swarm: String,
        /// How long the wait was, seconds.
        waited_s: f64,
    },
    /// SIGINT or SIGTERM arrived while waiting.
    #[error("interrupted while waiting for {0}")]
    Interrupted(&'static str),
    /// The world's announcement could not be read.
    #[error("unreadable run announcement: {0}")]
    BadAnnouncement(String),
    /// Looking at or cleaning a swarm's shared memory did not finish in time.
    #[error(
        "cannot {what} swarm '{swarm}' within {waited_s:.1} s (a damaged shared-memory file, or a process stopped while holding one); once none of its processes lives, `swarm-world clean --swarm {swarm}` removes its files"
    )]
    Stuck {
        /// The swarm.
        swarm: String,
        /// What was being done.
        what: &'static str,
        /// How long it was given.
        waited_s: f64,
    },
    /// The user's own directory in `/dev/shm` could not be found or made.
    #[error("the user's directory for swarms: {0}")]
    Private(String),
    /// A name could not be claimed for a reason other than its being held.
    #[error("cannot claim {name}: {why}")]
    Claim {
        /// The name.
        name: String,
        /// Why.
        why: String,
    },
    /// The world's doorbell could not be made, handed over or mapped.
    #[error("doorbell: {0}")]
    Doorbell(String),
    /// The signal handlers could not be installed.
    #[error("cannot handle signal {signal}")]
    Signal {
        /// The signal number.
        signal: i32,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// An iceoryx2 operation failed.
    #[error("cannot {what}")]
    Port {
        /// What was being done ("open the tick service", "send the pose").
        what: String,
        /// iceoryx2's error.
        #[source]
        source: Source,
    },
}

impl IpcError {
    /// Whether the error is bad usage (exit code 2: a bad name, an id the run does not have or
    /// that another agent holds) rather than a runtime failure (exit code 1, among them a
    /// swarm name a running world holds: the same command works once that world is gone).
    pub fn is_usage(&self) -> bool {
        matches!(
            self,
            Self::BadName(_)
                | Self::BadDomain(_)
                | Self::IdTaken { .. }
                | Self::NotInRun { .. }
                | Self::Limit(_)
        )
    }
}

impl IpcError {
    /// Whether a service had no room left for another port or node: the ports of processes
    /// that died hold their slots until someone removes their nodes.
    pub(crate) fn is_full(&self) -> bool {
        use iceoryx2::port::publisher::PublisherCreateError as Pub;
        use iceoryx2::port::subscriber::SubscriberCreateError as Sub;
        use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenError as Open;
        let Self::Port { source, .. } = self else {
            return false;
        };
        matches!(
            source.downcast_ref::<Pub>(),
            Some(Pub::ExceedsMaxSupportedPublishers)
        ) || matches!(
            source.downcast_ref::<Sub>(),
            Some(Sub::ExceedsMaxSupportedSubscribers)
        ) || matches!(
            source.downcast_ref::<Open>(),
            Some(Open::ExceedsMaxNumberOfNodes)
        )
    }
}

/// Wraps an iceoryx2 error as [`IpcError::Port`] saying what was being done.
pub(crate) fn port<E>(what: &str) -> impl FnOnce(E) -> IpcError + '_
where
    E: std::error::Error + Send + Sync + 'static,
{
    move |e| IpcError::Port {
        what: what.to_owned(),
        source: Box::new(e),
    }
}

/// The transport's result.
pub type Result<T, E = IpcError> = std::result::Result<T, E>;
