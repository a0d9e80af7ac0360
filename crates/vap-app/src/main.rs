//! VAP Studio, native.

#[cfg(not(target_arch = "wasm32"))]
fn main() -> eframe::Result {
    env_logger::init();
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("VAP Studio")
            .with_inner_size([1280.0, 820.0])
            .with_drag_and_drop(true),
        ..Default::default()
    };
    eframe::run_native(
        "VAP Studio",
        options,
        Box::new(|cc| Ok(Box::new(vap_app::VapApp::new(cc)))),
    )
}

#[cfg(target_arch = "wasm32")]
fn main() {
    // The web build starts from `vap_app::web::start` (wasm-bindgen), not from here.
}
