//! The core's debug and test read-backs (blocking: for tests, `--check` and the reference
//! comparisons, never the per-frame path): `Lsctr`, the shadow map and its matrices, the shadow
//! distances, the surface target.

use super::*;

impl Core {
    /// The in-scattered radiance `Lsctr` (`Rgba32Float`, rgb) of the last frame recorded, on
    /// the scattering grid, every light's summed (the one volumetric light's own target, which
    /// the adaptive method reuses, when there is one; [`Self::scatter_size`]), for hosts that
    /// composite it themselves or copy it (`COPY_SRC`). Valid once the frame's encoder was
    /// submitted, until the next frame is recorded.
    pub fn scatter_texture(&self) -> &wgpu::Texture {
        let mut volumetric = self.scatterings();
        match (volumetric.next(), volumetric.next()) {
            (Some(s), None) => &s.scatter.texture,
            _ => &self.sum.texture,
        }
    }

    /// In-scattered radiance `Lsctr` of the last frame at full resolution (upsampled if the
    /// scattering runs at reduced resolution).
    pub fn read_lsctr(&self, ctx: &GpuContext) -> Result<Vec<[f32; 3]>> {
        Ok(readback::read_rgba32f(ctx, self.lsctr_texture())?.into_iter().map(|p| [p[0], p[1], p[2]]).collect())
    }

    /// `Lsctr` on the scattering grid itself (what temporal reuse keeps), rgb.
    pub fn read_scatter(&self, ctx: &GpuContext) -> Result<Vec<[f32; 3]>> {
        Ok(readback::read_rgba32f(ctx, self.scatter_texture())?.into_iter().map(|p| [p[0], p[1], p[2]]).collect())
    }

    /// The passes of light slot `light` (the first filled slot for `None`).
    fn light(&self, light: Option<usize>) -> Result<&LightPasses> {
        let found = match light {
            None => self.lights.iter().flatten().next(),
            Some(i) => self.lights.get(i).and_then(Option::as_ref),
        };
        found.ok_or_else(|| Error::InvalidOption(format!("no light in slot {light:?} of the last frame")))
    }

    /// `(d_front, d_back)` per pixel of the last frame (hybrid and adaptive only), the first
    /// light's; `d_front` is infinite where no shadow polygon covers the pixel (`d_back` 0).
    pub fn read_shadow_distances(&self, ctx: &GpuContext) -> Result<Option<(Vec<f32>, Vec<f32>)>> {
        let l = self.light(None)?;
        let Some(volumes) = l.scattering.as_ref().and_then(|s| s.volumes.as_ref()) else { return Ok(None) };
        let f = readback::read_texture(ctx, volumes.front.current(&l.frame), 4)?;
        let b = readback::read_texture(ctx, volumes.back.current(&l.frame), 4)?;
        // The GPU's sentinel for "no polygon" stays inside the crate.
        let front = bytemuck::cast_slice::<u8, f32>(&f)
            .iter()
            .map(|&d| if d >= crate::passes::shadow_volumes::NONE_FRONT { f32::INFINITY } else { d })
            .collect();
        Ok(Some((front, bytemuck::cast_slice(&b).to_vec())))
    }

    /// The first face of the first light's shadow map of the last frame (depth per texel in
    /// [0, 1], 1 where no caster is; row-major) and its side in texels. A spot light has one
    /// face; a point light's cube has six.
    pub fn read_shadow_map(&self, ctx: &GpuContext) -> Result<(u32, Vec<f32>)> {
        let l = self.light(None)?;
        let texture = l.shadow_map.texture.current(&l.frame);
        let bytes = readback::read_texture(ctx, texture, 4)?;
        Ok((texture.width(), bytemuck::cast_slice(&bytes).to_vec()))
    }

    /// Every face of light slot `light`'s shadow map (the first light's for `None`) of the last
    /// frame with the matrices it was drawn with: the CPU reference's shadow-map visibility
    /// ([`crate::physics::reference::ReferenceWorld::with_shadow_map`]).
    pub fn read_shadow_map_visibility(
        &self,
        ctx: &GpuContext,
        light: Option<usize>,
    ) -> Result<crate::physics::reference::ShadowMapVisibility> {
        let l = self.light(light)?;
        let texture = l.shadow_map.texture.current(&l.frame);
        let depth = (0..texture.depth_or_array_layers())
            .map(|k| Ok(bytemuck::pod_collect_to_vec(&readback::read_texture_layer(ctx, texture, k, 4)?)))
            .collect::<Result<_>>()?;
        let clip_from_world = l.constants.as_ref().map(|c| c.faces.clone()).unwrap_or_default();
        Ok(crate::physics::reference::ShadowMapVisibility {
            size: texture.width(),
            clip_from_world,
            depth,
            offset: [0.0, 0.0],
        })
    }

    /// `(Ls.rgb, ds)` of the last frame.
    pub fn read_surface(&self, ctx: &GpuContext) -> Result<Vec<[f32; 4]>> {
        readback::read_rgba32f(ctx, self.targets.texture.current(&self.camera))
    }
}
