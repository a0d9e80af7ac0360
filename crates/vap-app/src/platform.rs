//! File picking and saving, per platform.

use std::sync::mpsc::Sender;

/// A file that arrived: its name, and its bytes or the one-line reason it was not read (too
/// large to read, a read the browser or the system refused).
pub type Arrival = (String, Result<Vec<u8>, String>);

/// Where picked and dropped files go: a channel, and the context to wake when one arrives. The
/// frame loop sleeps until an event, and a finished read is none: without the wake-up a file
/// would wait for the next mouse move.
#[derive(Debug, Clone)]
pub struct FileSink {
    tx: Sender<Arrival>,
    ctx: Option<egui::Context>,
}

impl FileSink {
    /// Files go to `tx`; `ctx` (none in headless tests) is woken for each.
    pub fn new(tx: Sender<Arrival>, ctx: Option<egui::Context>) -> Self {
        Self { tx, ctx }
    }

    /// Hands a file over and asks for a frame to take it.
    pub fn send(&self, name: String, bytes: Vec<u8>) {
        self.arrive((name, Ok(bytes)));
    }

    /// Reports a file that was not read, with the message to show (it names the file).
    pub fn refuse(&self, name: String, message: String) {
        self.arrive((name, Err(message)));
    }

    fn arrive(&self, arrival: Arrival) {
        // A closed channel means the app is gone; there is no one left to tell.
        let _ = self.tx.send(arrival);
        if let Some(ctx) = &self.ctx {
            ctx.request_repaint();
        }
    }
}

/// The file types the editor opens (extensions, for the pickers).
const OPEN_TYPES: [&str; 5] = ["csv", "tsv", "txt", "mat", "json"];
/// The file types a demonstration set takes.
const SET_TYPES: [&str; 4] = ["csv", "tsv", "txt", "mat"];

/// Asks the user for a file; its name and bytes arrive at `sink` (later: the dialog does not
/// block).
pub fn pick_file(sink: FileSink) {
    pick(false, &OPEN_TYPES, "Demonstrations and VAP documents", sink);
}

/// Asks the user for demonstration files; each arrives at `sink`, in the order picked.
pub fn pick_files(sink: FileSink) {
    pick(true, &SET_TYPES, "Demonstrations", sink);
}

/// Natively: the system dialog (rfd), on its own thread.
#[cfg(not(target_arch = "wasm32"))]
fn pick(multiple: bool, types: &[&str], label: &str, sink: FileSink) {
    let dialog = rfd::AsyncFileDialog::new()
        .add_filter(label, types)
        .add_filter("All files", &["*"]);
    spawn(async move {
        let files = if multiple {
            dialog.pick_files().await.unwrap_or_default()
        } else {
            dialog.pick_file().await.into_iter().collect()
        };
        for file in files {
            let name = folder_and_name(file.path());
            let size = std::fs::metadata(file.path()).map_or(0, |m| m.len());
            match vap_editor::limits::check_file_size(&name, size) {
                Ok(()) => sink.send(name, file.read().await),
                Err(message) => sink.refuse(name, message),
            }
        }
    });
}

/// "Sharpc/demo1.csv" for `/data/lasa/Sharpc/demo1.csv`: the name with its folder, so files
/// of the same name in different folders are told apart.
#[cfg(not(target_arch = "wasm32"))]
fn folder_and_name(path: &std::path::Path) -> String {
    let name = path
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    match path.parent().and_then(|p| p.file_name()) {
        Some(folder) => format!("{}/{name}", folder.to_string_lossy()),
        None => name,
    }
}

/// In the browser: a file input clicked from the user's own click, so the browser's file
/// chooser opens directly (no intermediate "Choose File / Ok" box); the chosen files are read
/// in order and handed over as they arrive.
#[cfg(target_arch = "wasm32")]
fn pick(multiple: bool, types: &[&str], _label: &str, sink: FileSink) {
    use wasm_bindgen::JsCast;
    use wasm_bindgen::closure::Closure;
    let input = web_sys::window()
        .and_then(|w| w.document())
        .and_then(|d| d.create_element("input").ok())
        .and_then(|e| e.dyn_into::<web_sys::HtmlInputElement>().ok());
    let Some(input) = input else {
        log::error!("could not open the file chooser");
        return;
    };
    input.set_type("file");
    input.set_multiple(multiple);
    let accept: Vec<String> = types.iter().map(|t| format!(".{t}")).collect();
    input.set_accept(&accept.join(","));
    let chosen = input.clone();
    let on_change = Closure::once_into_js(move || {
        let Some(list) = chosen.files() else {
            return;
        };
        let files: Vec<web_sys::File> = (0..list.length()).filter_map(|i| list.get(i)).collect();
        wasm_bindgen_futures::spawn_local(async move {
            for file in files {
                let name = file.name();
                // The size is known before the contents: a file too large is never read into
                // memory.
                if let Err(message) = vap_editor::limits::check_file_size(&name, file.size() as u64)
                {
                    sink.refuse(name, message);
                    continue;
                }
                match wasm_bindgen_futures::JsFuture::from(file.array_buffer()).await {
                    Ok(buffer) => sink.send(name, js_sys::Uint8Array::new(&buffer).to_vec()),
                    Err(e) => {
                        let message = format!("{name}: the browser could not read it ({e:?})");
                        sink.refuse(name, message);
                    }
                }
            }
        });
    });
    input.set_onchange(Some(on_change.unchecked_ref()));
    input.click();
}

#[cfg(not(target_arch = "wasm32"))]
fn spawn(task: impl std::future::Future<Output = ()> + Send + 'static) {
    // A native dialog blocks its own thread only.
    std::thread::spawn(move || pollster_block_on(task));
}

#[cfg(not(target_arch = "wasm32"))]
fn pollster_block_on(task: impl std::future::Future<Output = ()>) {
    use std::task::{Context, Wake, Waker};
    struct ThreadWaker(std::thread::Thread);
    impl Wake for ThreadWaker {
        fn wake(self: std::sync::Arc<Self>) {
            self.0.unpark();
        }
    }
    let waker = Waker::from(std::sync::Arc::new(ThreadWaker(std::thread::current())));
    let mut cx = Context::from_waker(&waker);
    let mut task = std::pin::pin!(task);
    while task.as_mut().poll(&mut cx).is_pending() {
        std::thread::park();
    }
}

/// Saves bytes under a suggested file name: a download in the browser (through a blob URL, so
/// the strict content security policy holds).
#[cfg(target_arch = "wasm32")]
pub fn save_bytes(name: &str, mime: &str, bytes: &[u8]) {
    use wasm_bindgen::JsCast;
    let result = (|| -> Option<()> {
        let window = web_sys::window()?;
        let document = window.document()?;
        let array = js_sys::Uint8Array::from(bytes);
        let parts = js_sys::Array::of1(&array);
        let opts = web_sys::BlobPropertyBag::new();
        opts.set_type(mime);
        let blob = web_sys::Blob::new_with_u8_array_sequence_and_options(&parts, &opts).ok()?;
        let url = web_sys::Url::create_object_url_with_blob(&blob).ok()?;
        let a: web_sys::HtmlAnchorElement = document.create_element("a").ok()?.dyn_into().ok()?;
        a.set_href(&url);
        a.set_download(name);
        a.click();
        let _ = web_sys::Url::revoke_object_url(&url);
        Some(())
    })();
    if result.is_none() {
        log::error!("could not start the download of {name}");
    }
}

/// Saves bytes under a suggested file name: a save dialog natively.
#[cfg(not(target_arch = "wasm32"))]
pub fn save_bytes(name: &str, _mime: &str, bytes: &[u8]) {
    let name = name.to_string();
    let bytes = bytes.to_vec();
    let (filter, ext) = match name.rsplit('.').next() {
        Some("png") => ("PNG image", "png"),
        Some("svg") => ("SVG drawing", "svg"),
        _ => ("VAP document", "json"),
    };
    std::thread::spawn(move || {
        if let Some(path) = rfd::FileDialog::new()
            .set_file_name(&name)
            .add_filter(filter, &[ext])
            .save_file()
            && let Err(e) = std::fs::write(&path, bytes)
        {
            log::error!("{}: {e}", path.display());
        }
    });
}

/// The page's address without its fragment (`https://host/sub/path/index.html?renderer=gl`),
/// the base of share links.
#[cfg(target_arch = "wasm32")]
pub fn page_url_without_fragment() -> Option<String> {
    let href = web_sys::window()?.location().href().ok()?;
    Some(match href.split_once('#') {
        Some((base, _)) => base.to_string(),
        None => href,
    })
}

/// Natively there is no page: `VAP_STUDIO_URL` (the address of a published web build), if set.
#[cfg(not(target_arch = "wasm32"))]
pub fn page_url_without_fragment() -> Option<String> {
    std::env::var("VAP_STUDIO_URL")
        .ok()
        .map(|u| u.trim().trim_end_matches('#').to_string())
        .filter(|u| !u.is_empty())
}

/// Reads a dropped file; its bytes arrive at `sink` (asynchronously in the browser).
#[cfg(target_arch = "wasm32")]
pub fn read_dropped(file: egui::DroppedFileHandle, name: String, sink: FileSink) {
    // The size is known before the contents: a file too large is never read into memory.
    let size = file.web_file().map_or(0.0, |f| f.size());
    if let Err(message) = vap_editor::limits::check_file_size(&name, size as u64) {
        sink.refuse(name, message);
        return;
    }
    wasm_bindgen_futures::spawn_local(async move {
        match file.bytes_async().await {
            Ok(bytes) => sink.send(name, bytes),
            Err(e) => {
                let message = format!("{name}: the browser could not read it ({e})");
                sink.refuse(name, message);
            }
        }
    });
}

/// Reads a dropped file; its bytes arrive at `sink`.
#[cfg(not(target_arch = "wasm32"))]
pub fn read_dropped(file: &egui::DroppedFileHandle, name: String, sink: &FileSink) {
    let size = std::fs::metadata(file.path()).map_or(0, |m| m.len());
    if let Err(message) = vap_editor::limits::check_file_size(&name, size) {
        sink.refuse(name, message);
        return;
    }
    match file.bytes() {
        Ok(bytes) => sink.send(name, bytes),
        Err(e) => sink.refuse(name.clone(), format!("{name}: could not be read ({e})")),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn a_file_handed_over_wakes_the_frame_loop() {
        // The frame loop sleeps until an event; a finished read must ask for a frame itself.
        let ctx = egui::Context::default();
        let wakes = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
        let counter = wakes.clone();
        ctx.set_request_repaint_callback(move |_| {
            counter.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        });
        let (tx, rx) = std::sync::mpsc::channel();
        let sink = FileSink::new(tx, Some(ctx.clone()));
        let before = wakes.load(std::sync::atomic::Ordering::SeqCst);
        std::thread::spawn(move || sink.send("a.csv".into(), b"t,x\n".to_vec()))
            .join()
            .unwrap();
        assert!(wakes.load(std::sync::atomic::Ordering::SeqCst) > before);
        assert_eq!(rx.try_recv().unwrap().0, "a.csv");
    }
}
