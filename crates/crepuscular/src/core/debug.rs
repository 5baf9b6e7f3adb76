//! The core's debug and test read-backs (blocking: for tests, `--check` and the reference
//! comparisons, never the per-frame path): `Lsctr`, the shadow map and its matrices, the shadow
//! distances, the surface target.

use super::*;

impl Core {
    /// The in-scattered radiance `Lsctr` (`Rgba32Float`, rgb) of the last frame recorded, on
    /// the scattering grid (what the adaptive method reuses; [`Self::scatter_size`]), for
    /// hosts that composite it themselves or copy it (`COPY_SRC`). Valid once the frame's
    /// encoder was submitted, until the next frame is recorded.
    pub fn scatter_texture(&self) -> &wgpu::Texture {
        &self.scatter.texture
    }

    /// In-scattered radiance `Lsctr` of the last frame at full resolution (upsampled if the
    /// scattering runs at reduced resolution).
    pub fn read_lsctr(&self, ctx: &GpuContext) -> Result<Vec<[f32; 3]>> {
        let texture = self.upsample.as_ref().map(|u| &u.texture).unwrap_or(&self.scatter.texture);
        Ok(readback::read_rgba32f(ctx, texture)?.into_iter().map(|p| [p[0], p[1], p[2]]).collect())
    }

    /// `Lsctr` on the scattering grid itself (what temporal reuse keeps), rgb.
    pub fn read_scatter(&self, ctx: &GpuContext) -> Result<Vec<[f32; 3]>> {
        Ok(readback::read_rgba32f(ctx, &self.scatter.texture)?.into_iter().map(|p| [p[0], p[1], p[2]]).collect())
    }

    /// `(d_front, d_back)` per pixel of the last frame (hybrid and adaptive only).
    pub fn read_shadow_distances(&self, ctx: &GpuContext) -> Result<Option<(Vec<f32>, Vec<f32>)>> {
        let Some(volumes) = &self.volumes else { return Ok(None) };
        let f = readback::read_texture(ctx, volumes.front.current(&self.frame), 4)?;
        let b = readback::read_texture(ctx, volumes.back.current(&self.frame), 4)?;
        Ok(Some((bytemuck::cast_slice(&f).to_vec(), bytemuck::cast_slice(&b).to_vec())))
    }

    /// The first face of the light's shadow map of the last frame (depth per texel in [0, 1],
    /// 1 where no caster is; row-major) and its side in texels. A spot light has one face; a
    /// point light's cube has six.
    pub fn read_shadow_map(&self, ctx: &GpuContext) -> Result<(u32, Vec<f32>)> {
        let texture = self.shadow_map.texture.current(&self.frame);
        let bytes = readback::read_texture(ctx, texture, 4)?;
        Ok((texture.width(), bytemuck::cast_slice(&bytes).to_vec()))
    }

    /// Every face of the light's shadow map of the last frame with the matrices it was drawn
    /// with: the CPU reference's shadow-map visibility
    /// ([`crate::physics::reference::ReferenceWorld::with_shadow_map`]).
    pub fn read_shadow_map_visibility(
        &self,
        ctx: &GpuContext,
    ) -> Result<crate::physics::reference::ShadowMapVisibility> {
        let texture = self.shadow_map.texture.current(&self.frame);
        let depth = (0..texture.depth_or_array_layers())
            .map(|k| Ok(bytemuck::pod_collect_to_vec(&readback::read_texture_layer(ctx, texture, k, 4)?)))
            .collect::<Result<_>>()?;
        let clip_from_world = self.constants.as_ref().map(|c| c.faces.clone()).unwrap_or_default();
        Ok(crate::physics::reference::ShadowMapVisibility {
            size: texture.width(),
            clip_from_world,
            depth,
            offset: [0.0, 0.0],
        })
    }

    /// `(Ls.rgb, ds)` of the last frame.
    pub fn read_surface(&self, ctx: &GpuContext) -> Result<Vec<[f32; 4]>> {
        readback::read_rgba32f(ctx, self.targets.texture.current(&self.frame))
    }
}
