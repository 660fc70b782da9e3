//! Thin wrappers over iceoryx2 ports, the same for every process: a topic is
//! a publish-subscribe service plus an event service; the sender notifies
//! after each send so that receivers sleep in a `WaitSet` (no polling).
//!
//! Back-pressure: every topic uses safe overflow (the oldest unread sample is
//! replaced) and publishers discard rather than retry, so a dead or stopped
//! subscriber can never block a publisher.

use core::time::Duration;

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::sample_mut::SampleMut;

use crate::error::{SchemaError, TransportError};
use crate::key::RunKey;
use crate::messages::Message;
use crate::run::{RunIdentity, Services, Topic};

/// A received sample, still in shared memory.
pub type Received<T> = Sample<ipc::Service, T, ()>;

/// An iceoryx2 node of one run, speaking one schema version.
pub struct Endpoint {
    node: Node<ipc::Service>,
    run: RunIdentity,
    key: RunKey,
    version: u32,
}

impl Endpoint {
    /// Creates the node `name` in `run`'s iceoryx2 configuration.
    ///
    /// `version` is normally [`crate::SCHEMA_VERSION`]; it is a parameter so
    /// that a process can be told to speak another one (the e2e test of the
    /// schema check), which is exactly what a binary built with another
    /// `QHEBB_SCHEMA_VERSION` does.
    pub fn new(run: &RunIdentity, name: &str, version: u32) -> Result<Self, TransportError> {
        crate::node::hangup_as_termination();
        crate::node::private_files();
        let key = run.key.clone().ok_or(TransportError::NoKey { run_id: run.run_id })?;
        let config = run.iceoryx_config()?;
        let node_name = NodeName::new(name).map_err(|e| TransportError::iox(format!("node name {name}"), e))?;
        let node = NodeBuilder::new()
            .name(&node_name)
            .config(&config)
            // Signals are the WaitSet's business: it returns on SIGINT/SIGTERM.
            .signal_handling_mode(SignalHandlingMode::HandleTerminationRequests)
            .create::<ipc::Service>()
            .map_err(|e| TransportError::iox(format!("create node {name} in run {:x}", run.run_id), e))?;
        Ok(Self { node, run: run.clone(), key, version })
    }

    pub fn node(&self) -> &Node<ipc::Service> {
        &self.node
    }

    pub fn run(&self) -> &RunIdentity {
        &self.run
    }

    /// The schema version this endpoint stamps and expects.
    pub fn version(&self) -> u32 {
        self.version
    }

    /// A WaitSet that returns on SIGINT/SIGTERM.
    pub fn waitset(&self) -> Result<WaitSet<ipc::Service>, TransportError> {
        WaitSetBuilder::new()
            .signal_handling_mode(SignalHandlingMode::HandleTerminationRequests)
            .create::<ipc::Service>()
            .map_err(|e| TransportError::iox("create waitset", e))
    }

    fn pubsub<T: Message>(
        &self,
        topic: &Topic,
    ) -> Result<iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, T, ()>, TransportError> {
        let name = ServiceName::new(topic.data).map_err(|e| TransportError::iox(topic.data, e))?;
        self.node
            .service_builder(&name)
            .publish_subscribe::<T>()
            .enable_safe_overflow(true)
            .subscriber_max_buffer_size(topic.buffer)
            .subscriber_max_borrowed_samples(2)
            .history_size(0)
            .max_publishers(topic.publishers)
            .max_subscribers(Services::MAX_SUBSCRIBERS)
            .max_nodes(Services::MAX_NODES)
            .open_or_create()
            .map_err(|e| TransportError::iox(format!("open or create service {}", topic.data), e))
    }

    fn event(&self, topic: &Topic) -> Result<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>, TransportError> {
        let name = ServiceName::new(topic.event).map_err(|e| TransportError::iox(topic.event, e))?;
        self.node
            .service_builder(&name)
            .event()
            .max_notifiers(topic.publishers + 2)
            .max_listeners(Services::MAX_SUBSCRIBERS + 2)
            .max_nodes(Services::MAX_NODES)
            .open_or_create()
            .map_err(|e| TransportError::iox(format!("open or create event {}", topic.event), e))
    }

    /// The publishing side of `topic`.
    pub fn sender<T: Message>(&self, topic: &Topic) -> Result<Sender<T>, TransportError> {
        let publisher = self
            .pubsub::<T>(topic)?
            .publisher_builder()
            .max_loaned_samples(1)
            .backpressure_strategy(BackpressureStrategy::DiscardData)
            .create()
            .map_err(|e| TransportError::iox(format!("publisher on {}", topic.data), e))?;
        let notifier = self.event(topic)?.notifier_builder().create().map_err(|e| TransportError::iox(format!("notifier on {}", topic.event), e))?;
        Ok(Sender { publisher, notifier, topic: topic.data, key: self.key.clone() })
    }

    /// The subscribing side of `topic`.
    pub fn receiver<T: Message>(&self, topic: &Topic) -> Result<Receiver<T>, TransportError> {
        let service = self.pubsub::<T>(topic)?;
        let subscriber =
            service.subscriber_builder().buffer_size(topic.buffer).create().map_err(|e| TransportError::iox(format!("subscriber on {}", topic.data), e))?;
        let listener = self.event(topic)?.listener_builder().create().map_err(|e| TransportError::iox(format!("listener on {}", topic.event), e))?;
        Ok(Receiver { subscriber, listener, topic: topic.data, version: self.version, run_id: self.run.run_id, key: self.key.clone() })
    }
}

/// Publisher + notifier of one topic.
pub struct Sender<T: Message> {
    publisher: Publisher<ipc::Service, T, ()>,
    notifier: Notifier<ipc::Service>,
    topic: &'static str,
    key: RunKey,
}

/// A message being written in place in shared memory.
pub struct Loan<'a, T: Message> {
    sample: SampleMut<ipc::Service, T, ()>,
    sender: &'a Sender<T>,
}

impl<T: Message> Sender<T> {
    /// Loans a chunk for the next message; write it through [`Loan::msg`].
    pub fn loan(&self) -> Result<Loan<'_, T>, TransportError> {
        let mut sample = self.publisher.loan_uninit().map_err(|e| TransportError::iox(format!("loan on {}", self.topic), e))?;
        if T::ZERO_ON_LOAN {
            sample.payload_mut().write(bytemuck::Zeroable::zeroed());
        }
        // SAFETY: `T: Message` implies `T: AnyBitPattern`, derived and so
        // checked by the compiler: every bit pattern is a valid `T`, and the
        // chunk is mapped (initialised) shared memory.
        let sample = unsafe { sample.assume_init() };
        Ok(Loan { sample, sender: self })
    }

    /// Sends a small message by value (commands, status).
    pub fn send_value(&self, value: T) -> Result<(), TransportError> {
        let mut loan = self.loan()?;
        *loan.msg() = value;
        loan.send()
    }
}

impl<T: Message> Loan<'_, T> {
    /// The message, in shared memory.
    pub fn msg(&mut self) -> &mut T {
        self.sample.payload_mut()
    }

    /// Tags the message with the run key, delivers it and wakes the receivers.
    pub fn send(mut self) -> Result<(), TransportError> {
        let topic = self.sender.topic;
        let header = self.sample.payload_mut().header_mut();
        header.tag = self.sender.key.tag(header);
        self.sample.send().map_err(|e| TransportError::iox(format!("send on {topic}"), e))?;
        self.sender.notifier.notify().map_err(|e| TransportError::iox(format!("notify on {topic}"), e))?;
        Ok(())
    }
}

/// Subscriber + listener of one topic.
pub struct Receiver<T: Message> {
    subscriber: Subscriber<ipc::Service, T, ()>,
    listener: Listener<ipc::Service>,
    topic: &'static str,
    version: u32,
    run_id: u64,
    key: RunKey,
}

/// A received message, or the reason it must be refused.
pub type Checked<T> = Result<Received<T>, Refused<T>>;

impl<T: Message> Receiver<T> {
    /// The listener to attach to a WaitSet.
    pub fn listener(&self) -> &Listener<ipc::Service> {
        &self.listener
    }

    /// Consumes pending wake-ups (call when the WaitSet reports this listener).
    pub fn drain_events(&self) {
        let _ = self.listener.try_wait(|_| {});
    }

    /// Waits up to `timeout` for a wake-up on this topic alone (tests, benches).
    pub fn wait(&self, timeout: Duration) -> Result<(), TransportError> {
        self.listener.timed_wait(|_| {}, timeout).map(|_| ()).map_err(|e| TransportError::iox(format!("wait on {}", self.topic), e))
    }

    /// The next message, checked: `Some(Err(..))` for a message that must be
    /// refused (no tag of the run's key, another schema version or run,
    /// NaN); `None` when empty. The tag is checked first, so that nothing
    /// a foreign process sends (a schema version it claims) is acted on.
    pub fn receive(&self) -> Result<Option<Checked<T>>, TransportError> {
        let sample = self.subscriber.receive().map_err(|e| TransportError::iox(format!("receive on {}", self.topic), e))?;
        Ok(sample.map(|s| {
            let header = s.payload().header();
            let checked =
                if self.key.tag(header) != header.tag { Err(SchemaError::Foreign { kind: T::KIND }) } else { s.payload().validate(self.version, self.run_id) };
            match checked {
                Ok(()) => Ok(s),
                Err(error) => Err(Refused { sample: s, error }),
            }
        }))
    }
}

/// A message that failed validation. Only its [`crate::Header`] may be trusted.
pub struct Refused<T: Message> {
    pub sample: Received<T>,
    pub error: SchemaError,
}

impl<T: Message> core::fmt::Debug for Refused<T> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "Refused({})", self.error)
    }
}

impl<T: Message> core::fmt::Display for Refused<T> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        self.error.fmt(f)
    }
}

impl<T: Message> std::error::Error for Refused<T> {}
