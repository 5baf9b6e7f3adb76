//! Opening and reloading scenes: a built-in name or a file, prepared for the renderer before
//! it replaces the running scene; on an error the last good scene keeps running and the error
//! is shown. Also what is said when the watched scene file disappears.
//!
//! No paper: command-line plumbing.

use crepuscular::scene::Scene;

use super::{scene_file, App};
use crate::console::{error_message, shown, shown_path};
use crate::view::settings::SceneValues;
use crate::view::watch::Watcher;

impl App {
    /// Loads `arg` (a built-in name or a file). `reload`: the same file again (a moved camera
    /// stays). On an error the last good scene keeps running and the error is shown.
    pub(super) fn load(&mut self, arg: &str, reload: bool) {
        let result = (|| -> Result<Scene, String> {
            let scene = crate::scene_arg::resolve(arg).map_err(|e| error_message(&e))?;
            if let Some(open) = &mut self.open {
                let values = SceneValues::of(&scene);
                let mut s = values.apply(&scene);
                s.camera = if reload { self.model.camera.camera.clone() } else { scene.camera.clone() };
                let options = self.model.good_options.render_options(self.model.size);
                open.engine.prepare(&s, self.model.scene_id + 1, options, self.model.good_options.antialias)?;
            }
            Ok(scene)
        })();
        let what = if reload { "reload" } else { "open" };
        match result {
            Ok(scene) => {
                let m = &mut self.model;
                m.scene_id += 1;
                m.values = SceneValues::of(&scene);
                m.camera.set_scene_camera(&scene.camera, !reload);
                if !reload || m.time.index() >= scene.timeline.frames {
                    m.time.seek(0);
                }
                m.base = scene;
                m.scene_arg = arg.to_string();
                m.scene_path = scene_file(arg);
                m.error = None;
                m.last_note = Some(format!("{what}: {}", m.scene_label()));
                note!("view: {what} {}", m.scene_label());
                self.watcher = m.scene_path.as_deref().map(Watcher::new);
                self.busy = true;
                if let Some(open) = &self.open {
                    open.window.set_title(&self.title());
                }
            }
            Err(e) => {
                let message = format!(
                    "{what} of {} failed, still showing the last good scene ({}): {e}",
                    shown(arg),
                    shown(&self.model.base.name)
                );
                note!("view: {message}");
                self.model.error = Some(message);
            }
        }
    }

    pub(super) fn reload(&mut self) {
        let arg = self.model.scene_arg.clone();
        self.load(&arg, true);
    }

    /// The watched scene file has disappeared: said in the window and on stderr (it used to
    /// go unsaid); the scene stays, and the file is reloaded if it comes back.
    pub(super) fn scene_file_gone(&mut self) {
        let Some(path) = self.watcher.as_ref().map(|w| w.path().to_path_buf()) else { return };
        let message = format!(
            "scene file {} is gone (deleted or moved): still showing the last loaded scene ({}); it is \
             reloaded if the file comes back",
            shown_path(&path),
            shown(&self.model.base.name)
        );
        note!("view: {message}");
        self.model.error = Some(message);
        self.busy = true;
    }
}
