//! The emulated drone's camera settings and its multiconfiguration: `AT*CONFIG_IDS` names the session,
//! profile and application the next CONFIG is for; `custom:session_id` (with those ids) opens a session, and
//! from then on a CONFIG whose ids are not the session's is acknowledged and ignored, as the SDK's drone does.
//! The codec, its frame rate and its bitrate are taken only inside a session; the camera channel anywhere.

use crate::params::Camera;

/// The ids of the default configuration (no session).
pub const NO_SESSION: &str = "00000000";

/// What the camera is set to, and the session it was set in.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VideoSettings {
    /// `video:video_codec` (0x81: H.264 360p).
    pub codec: u32,
    /// `video:codec_fps`.
    pub fps: u32,
    /// `video:bitrate`, kbit/s.
    pub bitrate_kbps: u32,
    /// `video:video_channel` (0 front, 1 bottom; 2 and 3 the AR.Drone 1.0's picture-in-picture).
    pub channel: u32,
    /// `custom:session_id`, `custom:profile_id`, `custom:application_id`.
    pub ids: [String; 3],
    /// The ids of the latest `AT*CONFIG_IDS`, for the CONFIG after it.
    pending: Option<[String; 3]>,
    /// The frame rate it booted with.
    pub boot_fps: u32,
}

impl VideoSettings {
    /// The drone's boot values: H.264 360p at `fps`, 1000 kbit/s, the front camera, no session.
    pub fn new(fps: u32) -> Self {
        Self {
            codec: 0x81,
            fps,
            bitrate_kbps: 1000,
            channel: 0,
            ids: [NO_SESSION; 3].map(str::to_owned),
            pending: None,
            boot_fps: fps,
        }
    }

    /// A session is open.
    pub fn in_session(&self) -> bool {
        self.ids[0] != NO_SESSION
    }

    /// `AT*CONFIG_IDS`: the ids of the next CONFIG.
    pub fn config_ids(&mut self, session: &str, profile: &str, application: &str) {
        self.pending = Some([session, profile, application].map(|s| s.trim().to_ascii_lowercase()));
    }

    /// A CONFIG: whether this module handled the key (`custom:` ids and `video:` keys), and whether the
    /// drone may apply other keys under these ids (false inside a session when the ids are not its own).
    pub fn config(&mut self, key: &str, value: &str) -> (bool, bool) {
        let ids = self.pending.take();
        let v = value.trim();
        let slot = match key {
            "custom:session_id" => Some(0),
            "custom:profile_id" => Some(1),
            "custom:application_id" => Some(2),
            _ => None,
        };
        if let Some(i) = slot {
            // An id is switched to only when the CONFIG_IDS before it names it (the SDK's rule).
            let named = ids
                .as_ref()
                .is_some_and(|ids| ids[i] == v.to_ascii_lowercase());
            if named && v.len() == 8 && v.chars().all(|c| c.is_ascii_hexdigit()) {
                self.ids[i] = v.to_ascii_lowercase();
            }
            return (true, false);
        }
        let own = !self.in_session() || ids.as_ref() == Some(&self.ids);
        let num = v.parse::<u32>().ok();
        let taken = match (key, num) {
            ("video:video_channel", Some(c)) if own && c <= 3 => {
                self.channel = c;
                true
            }
            (k, _) if !k.starts_with("video:") => return (false, own),
            // The codec, its frame rate and its bitrate: in a session only.
            _ if !own || !self.in_session() => true,
            ("video:video_codec", Some(c)) if [0x80, 0x81, 0x83].contains(&c) => {
                self.codec = c;
                true
            }
            ("video:codec_fps", Some(f)) if (1..=30).contains(&f) => {
                self.fps = f;
                true
            }
            ("video:bitrate", Some(b)) if (250..=4000).contains(&b) => {
                self.bitrate_kbps = b;
                true
            }
            _ => true,
        };
        (taken, own)
    }

    /// The camera streamed: 0 and 2 the front one, 1 and 3 the bottom one.
    pub fn camera(&self) -> Camera {
        if self.channel % 2 == 1 {
            Camera::Bottom
        } else {
            Camera::Front
        }
    }

    /// The dump's lines of the camera and the session.
    pub fn dump_lines(&self) -> String {
        format!(
            "video:video_codec = {}\nvideo:codec_fps = {}\nvideo:bitrate = {}\nvideo:video_channel = {}\n\
             custom:application_id = {}\ncustom:profile_id = {}\ncustom:session_id = {}\n",
            self.codec,
            self.fps,
            self.bitrate_kbps,
            self.channel,
            self.ids[2],
            self.ids[1],
            self.ids[0]
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_codec_is_taken_only_in_a_session_and_only_under_its_ids() {
        let mut v = VideoSettings::new(30);
        // Outside a session: the channel is taken, the codec is not.
        v.config("video:video_channel", "1");
        v.config("video:video_codec", "131");
        assert_eq!((v.channel, v.codec), (1, 0x81));
        // A session opened the SDK's way: CONFIG_IDS naming it, then custom:session_id.
        v.config_ids("61f34f65", "6b719301", "ca914266");
        v.config("custom:session_id", "61f34f65");
        v.config_ids("61f34f65", "6b719301", "ca914266");
        v.config("custom:profile_id", "6b719301");
        v.config_ids("61f34f65", "6b719301", "ca914266");
        v.config("custom:application_id", "ca914266");
        assert!(v.in_session());
        // A CONFIG without the ids is ignored now, one with them taken.
        assert_eq!(v.config("video:codec_fps", "15"), (true, false));
        assert_eq!(v.fps, 30);
        v.config_ids("61f34f65", "6b719301", "ca914266");
        v.config("video:codec_fps", "15");
        v.config_ids("61f34f65", "6b719301", "ca914266");
        v.config("video:video_codec", "131");
        assert_eq!((v.fps, v.codec), (15, 0x83));
        // An id switched to without CONFIG_IDS naming it is not.
        v.config("custom:session_id", "deadbeef");
        assert_eq!(v.ids[0], "61f34f65");
        assert!(v.dump_lines().contains("custom:session_id = 61f34f65"));
    }
}
