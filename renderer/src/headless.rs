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
pub fn test_renderer(force_portable: bool) -> Option<crate::Renderer> {
    let gpu = match crate::GpuContext::new_headless_with_tier(crate::AdapterPreference::Cpu, force_portable) {
        Ok(gpu) => gpu,
        Err(e) if std::env::var_os("CI").is_none() => {
            eprintln!("skipping GPU test: no adapter ({e})");
            return None;
        }
        Err(e) => panic!("CI needs a GPU adapter (lavapipe): {e}"),
    };
    match crate::Renderer::new(gpu) {
        Ok(renderer) => Some(renderer),
        Err(e) => panic!("the renderer does not start on the CPU adapter: {e}"),
    }
}
