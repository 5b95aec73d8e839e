//! Reading a texture back to the CPU as an `image::RgbaImage` (tests, thumbnails, the
//! `render` command and benchmarks).

/// Copies an RGBA8 texture into an image, blocking until the GPU is done.
pub fn read_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
) -> Result<image::RgbaImage, String> {
    let (width, height) = (texture.width(), texture.height());
    let unpadded = width * 4;
    let padded = unpadded.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: u64::from(padded) * u64::from(height),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("readback") });
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(height),
            },
        },
        wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
    );
    queue.submit([encoder.finish()]);
    let (tx, rx) = std::sync::mpsc::channel();
    buffer.slice(..).map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| e.to_string())?;
    rx.recv().map_err(|e| e.to_string())?.map_err(|e| e.to_string())?;
    let view = buffer.slice(..).get_mapped_range().map_err(|e| e.to_string())?;
    let mut pixels = Vec::with_capacity((unpadded * height) as usize);
    for row in view.chunks(padded as usize).take(height as usize) {
        pixels.extend_from_slice(&row[..unpadded as usize]);
    }
    drop(view);
    buffer.unmap();
    image::RgbaImage::from_raw(width, height, pixels).ok_or_else(|| "readback size mismatch".to_owned())
}

/// A renderer on the CPU adapter (lavapipe) for tests, or `None` with the reason printed where
/// this machine has no adapter. Under CI (`CI` set) a missing adapter is a failure, never a
/// silent skip. `force_portable` asks for the portable tier whatever the adapter offers.
///
/// A test that does not force the portable tier claims the full one: where the adapter only
/// offers the portable tier (stock Mesa 22, the GL backend) it fails with the reason, unless
/// `RENDERER_TIER=portable` asked for that tier for the whole run. Otherwise a "full tier"
/// golden would quietly compare a portable image.
pub fn test_renderer(force_portable: bool) -> Option<crate::Renderer> {
    let options = crate::DeviceOptions { force_portable, ..crate::DeviceOptions::default() };
    let gpu = test_gpu(options)?;
    let info = gpu.adapter.get_info();
    let adapter = format!("{} ({:?}, driver {} {})", info.name, info.backend, info.driver, info.driver_info);
    if let Err(reason) = check_claimed_tier(force_portable, gpu.caps.tier, portable_requested(), &adapter) {
        panic!("{reason}");
    }
    match crate::Renderer::new(gpu) {
        Ok(renderer) => Some(renderer),
        Err(e) => panic!("the renderer does not start on the CPU adapter: {e}"),
    }
}

/// A GPU context on the CPU adapter with `options` for a test, or `None` (with the reason
/// printed) where this machine has no adapter; under CI (`CI` set) a missing adapter panics.
/// Unlike [`test_renderer`] it checks no tier claim (the options may drop features on purpose).
pub fn test_gpu(options: crate::DeviceOptions) -> Option<crate::GpuContext> {
    match crate::GpuContext::new_headless_with_options(crate::AdapterPreference::Cpu, options) {
        Ok(gpu) => Some(gpu),
        Err(e) if std::env::var_os("CI").is_none() => {
            eprintln!("skipping GPU test: no adapter ({e})");
            None
        }
        Err(e) => panic!("CI needs a GPU adapter (lavapipe): {e}"),
    }
}

/// Whether test data at `path` (usually under `../shared/testdata`) is present: `false`, with
/// the reason printed, where it is absent on a developer's machine, so the test can skip. Under
/// CI (`CI` set) missing data is a failure: a test that skips there tests nothing.
///
/// # Panics
/// Under CI when `path` does not exist.
pub fn test_data_present(path: &std::path::Path) -> bool {
    match test_data_verdict(path.exists(), std::env::var_os("CI").is_some(), path) {
        Ok(present) => present,
        Err(reason) => panic!("{reason}"),
    }
}

/// [`test_data_present`]'s rule: present, skip (printed) or, under CI, an error.
fn test_data_verdict(exists: bool, under_ci: bool, path: &std::path::Path) -> Result<bool, String> {
    if exists {
        return Ok(true);
    }
    if under_ci {
        return Err(format!(
            "CI needs the test data at {} (check out ../shared beside the repository)",
            path.display()
        ));
    }
    eprintln!("skipping: test data {} is absent", path.display());
    Ok(false)
}

/// Whether the run asked for the portable tier through [`crate::device::TIER_ENV`].
fn portable_requested() -> bool {
    std::env::var(crate::device::TIER_ENV).is_ok_and(|v| v.eq_ignore_ascii_case("portable"))
}

/// The tier a test asked for against the one it got: `Err` with the reason when a test that
/// claims the full tier runs on the portable one without `RENDERER_TIER=portable`.
fn check_claimed_tier(
    force_portable: bool,
    got: crate::Tier,
    portable_requested: bool,
    adapter: &str,
) -> Result<(), String> {
    if force_portable || portable_requested || got == crate::Tier::Full {
        return Ok(());
    }
    Err(format!(
        "this test claims the full tier, but {adapter} only offers the portable tier \
         (it lacks binding arrays, indirect-count draws or timestamps); install Mesa 25's lavapipe \
         (`apt-get install -t bookworm-backports mesa-vulkan-drivers`) or run with RENDERER_TIER=portable"
    ))
}

#[cfg(test)]
mod tests {
    use super::{check_claimed_tier, test_data_verdict};
    use crate::Tier;

    const ADAPTER: &str = "llvmpipe (Vulkan, driver llvmpipe Mesa 22.3.6)";

    #[test]
    fn a_full_tier_claim_on_the_portable_tier_fails_unless_portable_was_asked_for() {
        let err = check_claimed_tier(false, Tier::Portable, false, ADAPTER).expect_err("must fail");
        assert!(err.contains("claims the full tier") && err.contains("RENDERER_TIER=portable"), "{err}");
        assert!(err.contains("Mesa 22.3.6"), "names the driver: {err}");
        check_claimed_tier(false, Tier::Portable, true, ADAPTER).expect("RENDERER_TIER=portable asked for it");
        check_claimed_tier(true, Tier::Portable, false, ADAPTER).expect("the test forced the portable tier");
        check_claimed_tier(false, Tier::Full, false, ADAPTER).expect("got what it claimed");
    }

    #[test]
    fn missing_test_data_skips_on_a_developer_machine_and_fails_under_ci() {
        let path = std::path::Path::new("../shared/testdata/absent.glb");
        assert_eq!(test_data_verdict(true, true, path), Ok(true));
        assert_eq!(test_data_verdict(false, false, path), Ok(false), "skips outside CI");
        let err = test_data_verdict(false, true, path).expect_err("fails under CI");
        assert!(err.contains("absent.glb"), "{err}");
    }
}
