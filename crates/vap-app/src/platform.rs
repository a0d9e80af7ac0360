//! File picking and saving, per platform.

use std::sync::mpsc::Sender;

/// Where picked and dropped files go: a channel, and the context to wake when one arrives. The
/// frame loop sleeps until an event, and a finished read is none: without the wake-up a file
/// would wait for the next mouse move.
#[derive(Debug, Clone)]
pub struct FileSink {
    tx: Sender<(String, Vec<u8>)>,
    ctx: Option<egui::Context>,
}

impl FileSink {
    /// Files go to `tx`; `ctx` (none in headless tests) is woken for each.
    pub fn new(tx: Sender<(String, Vec<u8>)>, ctx: Option<egui::Context>) -> Self {
        Self { tx, ctx }
    }

    /// Hands a file over and asks for a frame to take it.
    pub fn send(&self, name: String, bytes: Vec<u8>) {
        // A closed channel means the app is gone; there is no one left to tell.
        let _ = self.tx.send((name, bytes));
        if let Some(ctx) = &self.ctx {
            ctx.request_repaint();
        }
    }
}

/// Asks the user for a file; its name and bytes arrive at `sink` (maybe later, on the web).
pub fn pick_file(sink: FileSink) {
    let dialog = rfd::AsyncFileDialog::new()
        .add_filter(
            "Demonstrations and VAP documents",
            &["csv", "tsv", "txt", "mat", "json"],
        )
        .add_filter("All files", &["*"]);
    let task = async move {
        if let Some(file) = dialog.pick_file().await {
            let bytes = file.read().await;
            sink.send(file.file_name(), bytes);
        }
    };
    spawn(task);
}

#[cfg(target_arch = "wasm32")]
pub(crate) fn spawn(task: impl std::future::Future<Output = ()> + 'static) {
    wasm_bindgen_futures::spawn_local(task);
}

#[cfg(not(target_arch = "wasm32"))]
pub(crate) fn spawn(task: impl std::future::Future<Output = ()> + Send + 'static) {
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
    wasm_bindgen_futures::spawn_local(async move {
        match file.bytes_async().await {
            Ok(bytes) => sink.send(name, bytes),
            Err(e) => log::error!("{name}: {e}"),
        }
    });
}

/// Reads a dropped file; its bytes arrive at `sink`.
#[cfg(not(target_arch = "wasm32"))]
pub fn read_dropped(file: &egui::DroppedFileHandle, name: String, sink: &FileSink) {
    match file.bytes() {
        Ok(bytes) => sink.send(name, bytes),
        Err(e) => log::error!("{name}: {e}"),
    }
}
