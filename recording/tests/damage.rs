//! Recordings written and read back, then truncated and corrupted: the
//! reader names where the damage is and keeps the frames before it.

use std::path::Path;

use foxglove::messages::{CompressedImage, FrameTransform, SceneUpdate};
use foxglove::Decode;
use recording::reader::DamageKind;
use recording::schema::{PersonMsg, StateMsg, SteeringMsg};
use recording::{read, RecordedFrame, RecordingError, RecordingMeta, RecordingWriter};

const FRAMES: u64 = 24;

fn frame(i: u64) -> RecordedFrame {
    let info = shm_schemas::FrameInfo { autopilot: (i as f32 * 0.37).sin() * 0.2, segment: (i / 10) as u32, ..Default::default() };
    // A smooth image that changes with i: PNG keeps it small but not trivial.
    let image: Vec<u8> = (0..shm_schemas::FRAME_BYTES).map(|b| ((b / 3 % 500) as u64 * 7 + b as u64 / 1500 + i * 13) as u8).collect();
    RecordedFrame {
        state: StateMsg::new(i, 0, "clear", i * 100_000_000, &info),
        steering: SteeringMsg { frame: i, autopilot: info.autopilot, applied: info.autopilot, applied_source: 0 },
        gist: (0..2048).map(|j| ((i * 2048 + j) as f32 * 0.001).sin().abs() * 0.1).collect(),
        image: Some(image),
    }
}

/// The metadata of a town1 recording in clear weather, one frame in `stride`.
fn meta(stride: u32) -> RecordingMeta {
    RecordingMeta {
        town: "town1".into(),
        weathers: vec!["clear".into()],
        stride,
        schema_version: shm_schemas::SCHEMA_VERSION,
        start_unix_ns: 1_766_000_000_000_000_000,
    }
}

fn write(path: &Path) -> Vec<RecordedFrame> {
    let meta = meta(2);
    // Small chunks: a few frames each, so that damage costs a few frames.
    let mut w = RecordingWriter::with_chunk_size(path, &meta, 64 * 1024).unwrap();
    let frames: Vec<RecordedFrame> = (0..FRAMES).map(frame).collect();
    for f in &frames {
        w.write(f, None).unwrap();
    }
    assert_eq!(w.finish().unwrap(), FRAMES);
    frames
}

#[test]
fn round_trip_keeps_every_value() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("r.mcap");
    let frames = write(&p);
    let rec = read(&p, true).unwrap();
    assert!(rec.damage.is_none(), "{:?}", rec.damage);
    assert_eq!(rec.meta.town, "town1");
    assert_eq!(rec.meta.hz(), 10.0);
    assert_eq!(rec.frames, frames);
    // Without images the rest is the same.
    let light = read(&p, false).unwrap();
    assert!(light.frames.iter().all(|f| f.image.is_none()));
    assert_eq!(light.frames.iter().map(|f| &f.gist).collect::<Vec<_>>(), frames.iter().map(|f| &f.gist).collect::<Vec<_>>());
}

#[test]
fn truncated_recording_names_the_offset_and_keeps_earlier_frames() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("r.mcap");
    let frames = write(&p);
    let bytes = std::fs::read(&p).unwrap();
    for cut in [bytes.len() / 2, bytes.len() * 3 / 4, bytes.len() - 1] {
        let t = dir.path().join(format!("cut{cut}.mcap"));
        std::fs::write(&t, &bytes[..cut]).unwrap();
        let rec = read(&t, true).unwrap();
        let d = rec.damage.clone().expect("damage reported");
        assert!(d.offset as usize <= cut, "damage at {} beyond the cut {cut}", d.offset);
        assert_eq!(d.frames, rec.frames.len());
        let text = d.to_string();
        assert!(text.contains(&format!("byte {}", d.offset)) && text.contains("truncated"), "{text}");
        assert!(!rec.frames.is_empty() && rec.frames.len() as u64 <= FRAMES);
        assert_eq!(rec.frames[..], frames[..rec.frames.len()], "frames before the damage differ");
        if cut < bytes.len() / 2 + 1 {
            assert!(rec.frames.len() < FRAMES as usize, "a cut in the middle lost nothing");
        }
    }
}

#[test]
fn corrupt_chunk_is_detected_by_its_crc() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("r.mcap");
    let frames = write(&p);
    let mut bytes = std::fs::read(&p).unwrap();
    let at = bytes.len() / 2;
    bytes[at] ^= 0x5a;
    let c = dir.path().join("corrupt.mcap");
    std::fs::write(&c, &bytes).unwrap();
    let rec = read(&c, true).unwrap();
    let d = rec.damage.clone().expect("damage reported");
    assert!(matches!(d.kind, DamageKind::ChunkCrc { .. }), "{d}");
    assert!((d.offset as usize) < at);
    assert!(d.to_string().contains(&format!("corrupt chunk at byte {}", d.offset)), "{d}");
    assert!(rec.frames.len() < FRAMES as usize);
    assert_eq!(rec.frames[..], frames[..rec.frames.len()]);
}

#[test]
fn unusable_files_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("r.mcap");
    write(&p);
    let bytes = std::fs::read(&p).unwrap();
    let not = dir.path().join("not.mcap");
    std::fs::write(&not, b"hello, not a recording").unwrap();
    assert!(matches!(read(&not, false), Err(RecordingError::NotMcap { .. })));
    // Cut inside the first chunk: nothing before the damage.
    let early = dir.path().join("early.mcap");
    std::fs::write(&early, &bytes[..2000]).unwrap();
    match read(&early, false) {
        Err(e @ RecordingError::Unusable { .. }) => assert!(e.to_string().contains("truncated at byte"), "{e}"),
        other => panic!("expected an unusable recording, got {other:?}"),
    }
    assert!(matches!(read(&dir.path().join("missing.mcap"), false), Err(RecordingError::Io { .. })));
}

#[test]
fn standard_mcap_readers_accept_the_file() {
    // What Foxglove relies on: the summary (schemas, channels, indexes) and
    // every message readable by the reference reader.
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("r.mcap");
    write(&p);
    let bytes = std::fs::read(&p).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary section");
    assert_eq!(summary.channels.len(), 7);
    let topics: Vec<&str> = summary.channels.values().map(|c| c.topic.as_str()).collect();
    for t in ["/camera/image", "/camera/calibration", "/scene", "/vehicle/state", "/autopilot/steering", "/vision/gist", "/tf"] {
        assert!(topics.contains(&t), "{topics:?}");
    }
    for c in summary.channels.values() {
        let schema = c.schema.as_ref().expect("a schema");
        match c.topic.as_str() {
            // Our own messages in JSON, the features in protobuf.
            "/vehicle/state" | "/autopilot/steering" => assert!(c.message_encoding == "json" && schema.encoding == "jsonschema", "{}", c.topic),
            "/vision/gist" => assert!(c.message_encoding == "protobuf" && schema.encoding == "protobuf" && schema.name == "qhebb.Gist"),
            // Foxglove's own schemas, as the live bridge serves them.
            _ => assert!(c.message_encoding == "protobuf" && schema.name.starts_with("foxglove.") && !schema.data.is_empty(), "{}", c.topic),
        }
    }
    let messages = mcap::MessageStream::new(&bytes).unwrap().collect::<Result<Vec<_>, _>>().unwrap();
    let count = |topic: &str| messages.iter().filter(|m| m.channel.topic == topic).count() as u64;
    for t in ["/camera/image", "/vehicle/state", "/autopilot/steering", "/vision/gist", "/tf"] {
        assert_eq!(count(t), FRAMES, "{t}");
    }
    assert_eq!(count("/camera/calibration"), 1);
    // The town, then the trail: 24 frames at 10 Hz over 3 segments of 10,
    // 10 and 4 frames, each trail written when it starts, after a second and
    // complete at its end.
    let scenes: Vec<SceneUpdate> = messages.iter().filter(|m| m.channel.topic == "/scene").map(|m| SceneUpdate::decode(&m.data[..]).unwrap()).collect();
    assert_eq!(scenes[0].entities.iter().map(|e| e.id.as_str()).collect::<Vec<_>>(), ["town/roads", "town/solids"]);
    let trail = |s: &SceneUpdate| s.entities.iter().find(|e| e.id == "trail").map(|e| e.lines[0].points.len());
    assert_eq!(scenes[1..].iter().map(trail).collect::<Vec<_>>(), [1, 10, 1, 10, 1, 4].map(Some));
    // Each with its segment's route, as town1 has it.
    let town = sim::town::Town::from_spec("town1").unwrap();
    let route = |s: &SceneUpdate| s.entities.iter().find(|e| e.id == "route").map(|e| e.lines[0].points.len());
    let routes: Vec<_> = [0, 0, 1, 1, 2, 2].iter().map(|&i| Some(town.segments[i].route.len())).collect();
    assert_eq!(scenes[1..].iter().map(route).collect::<Vec<_>>(), routes);
    assert_eq!(summary.stats.map(|s| s.message_count), Some(messages.len() as u64));
    // Real times: the recording's start plus the frames' simulated time.
    assert!(messages.iter().all(|m| m.log_time >= 1_766_000_000_000_000_000), "log times start at the recording's wall-clock start");
    let pose = messages.iter().find(|m| m.channel.topic == "/tf").unwrap();
    let tf = FrameTransform::decode(&pose.data[..]).unwrap();
    assert_eq!((tf.parent_frame_id.as_str(), tf.child_frame_id.as_str()), ("world", "car"));
    let image = messages.iter().find(|m| m.channel.topic == "/camera/image").unwrap();
    let image = CompressedImage::decode(&image.data[..]).unwrap();
    assert!(image.format == "png" && image.data.starts_with(b"\x89PNG"));
}

#[test]
fn a_taught_recording_has_the_person_channel_and_still_reads() {
    // teach --record: a sixth message per frame, which replay and tune skip.
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("t.mcap");
    let meta = meta(1);
    let mut w = RecordingWriter::create(&p, &meta).unwrap();
    let frames: Vec<RecordedFrame> = (0..3).map(frame).collect();
    for f in &frames {
        w.write(f, None).unwrap();
        let person = PersonMsg { frame: f.index(), steer: 0.25, touched: true, driver: "person".into(), applied: 0.25, label: 0.25, trained: true };
        w.write_person(&person).unwrap();
    }
    assert_eq!(w.finish().unwrap(), 3);
    let bytes = std::fs::read(&p).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary section");
    let person = summary.channels.values().find(|c| c.topic == "/person/steering").expect("the person channel");
    let schema = person.schema.as_ref().expect("a schema");
    assert!(person.message_encoding == "json" && schema.encoding == "jsonschema" && schema.name == "qhebb.Person");
    let messages = mcap::MessageStream::new(&bytes).unwrap().collect::<Result<Vec<_>, _>>().unwrap();
    let people: Vec<PersonMsg> = messages.iter().filter(|m| m.channel.topic == "/person/steering").map(|m| serde_json::from_slice(&m.data).unwrap()).collect();
    assert_eq!(people.iter().map(|m| m.frame).collect::<Vec<_>>(), [0, 1, 2]);
    assert_eq!(read(&p, true).unwrap().frames, frames);
}

/// Re-saved the way another MCAP tool would (every record through the
/// `mcap` crate's writer, zstd chunks): the recording reads the same, and a
/// corrupt compressed chunk is still caught by its CRC.
#[test]
fn a_recording_recompressed_with_zstd_reads_the_same() {
    let dir = tempfile::tempdir().unwrap();
    let (plain, packed) = (dir.path().join("plain.mcap"), dir.path().join("zstd.mcap"));
    let frames = write(&plain);
    let bytes = std::fs::read(&plain).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary section");
    let file = std::io::BufWriter::new(std::fs::File::create(&packed).unwrap());
    let mut out = mcap::WriteOptions::new().compression(Some(mcap::Compression::Zstd)).chunk_size(Some(256 * 1024)).create(file).unwrap();
    for index in &summary.metadata_indexes {
        out.write_metadata(&mcap::read::metadata(&bytes, index).unwrap()).unwrap();
    }
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        out.write(&m.unwrap()).unwrap();
    }
    out.finish().unwrap();
    drop(out);
    let packed_bytes = std::fs::read(&packed).unwrap();
    let chunks = mcap::Summary::read(&packed_bytes).unwrap().unwrap().chunk_indexes;
    assert!(!chunks.is_empty() && chunks.iter().all(|c| c.compression == "zstd"), "{chunks:?}");

    let again = read(&packed, true).unwrap();
    assert!(again.damage.is_none(), "{:?}", again.damage);
    assert_eq!(again.frames, frames);
    assert_eq!(again.meta, read(&plain, true).unwrap().meta);

    // A flipped byte inside the first compressed chunk's data.
    let first = &chunks[0];
    let mut bad = packed_bytes.clone();
    bad[(first.chunk_start_offset + first.chunk_length - 100) as usize] ^= 0x5a;
    std::fs::write(&packed, &bad).unwrap();
    match read(&packed, true) {
        Err(RecordingError::Unusable { damage, .. }) => assert_eq!(damage.offset, first.chunk_start_offset, "{damage}"),
        other => panic!("a corrupt first chunk must leave nothing usable: {other:?}"),
    }
}
