//! One light's share of the core's frame ([`LightPasses`]): its shadow map and frame uniform,
//! and, for a volumetric light, its in-scattering passes — the shadow volumes (hybrid), the
//! shadow map's min/max hierarchy (analytic), its scattering target, its temporal state and
//! mask (adaptive) and its froxel grid. Each light keeps its own history, so a light that does
//! not move or change costs no recompute, and the exact mask of a frame is the union of each
//! light's changes; the frame's `Lsctr` is the sum of the lights' (`passes/light_sum.rs`).
//!
//! Follows the thesis (H.-Y. Lin, temporally adaptive sampling) per light; its Eq. 1 summed over
//! the light sources.

use super::*;
use crate::scene::Light;

/// The temporal state of one light's scattering (adaptive).
pub(super) struct Temporal {
    pub(super) mask: TemporalMask,
    pub(super) stencil: Option<StencilPass>,
    pub(super) thesis: Option<ThesisMaskPass>,
    /// What the history belongs to (`None`: no history yet).
    pub(super) history: Option<HistoryKey>,
    pub(super) frames_since_full: u32,
    /// Whether the masked arms' pipelines were warmed up (on the first frame recorded).
    pub(super) warmed: bool,
}

/// The froxel passes and what their history belongs to (`None`: no history yet), with the view
/// depth the grid reaches (the scene's farthest point from the eye over the animation).
pub(super) struct Froxel {
    pub(super) pass: FroxelPass,
    pub(super) history: Option<(HistoryKey, f32)>,
}

/// A volumetric light's in-scattering passes.
pub(super) struct Scattering {
    /// Shadow volumes (hybrid and adaptive over it).
    pub(super) volumes: Option<Box<ShadowVolumePass>>,
    /// The shadow map's min/max depth hierarchy (analytic).
    pub(super) depth_bounds: Option<DepthBounds>,
    /// Its `Lsctr` on the scattering grid (what the adaptive method reuses).
    pub(super) scatter: ScatterPass,
    pub(super) temporal: Option<Temporal>,
    pub(super) froxel: Option<Froxel>,
}

/// One light's passes: see the [module documentation](self).
pub(super) struct LightPasses {
    /// Told apart from a light built later in the same slot (the upsample rebinds its input).
    pub(super) id: u64,
    /// The light of the frame last prepared.
    pub(super) light: Light,
    pub(super) constants: Option<FrameConstants>,
    /// Its cull rectangle `[x0, y0, x1, y1)` on the scattering grid ([`cull_rect`]), with the
    /// constants.
    pub(super) cull: [u32; 4],
    /// The cull rectangle outside which its scattering target is known to hold zeros (set by a
    /// full recompute over it; masked frames store zeros outside it too), so that a full
    /// recompute over the same rectangle need not clear it again.
    pub(super) zeroed: Option<[u32; 4]>,
    /// The animated objects' reach from this light over the timeline, and what it was for.
    reach: Option<(ReachKey, f32)>,
    pub(super) shadow_map: ShadowMapPass,
    pub(super) frame: FrameResources,
    /// `None`: a light that only lights the surfaces.
    pub(super) scattering: Option<Scattering>,
}

/// What a light's passes are built over: the core's shared parts.
pub(super) struct Shared<'a> {
    pub(super) device: &'a wgpu::Device,
    pub(super) options: &'a RenderOptions,
    pub(super) geometry: &'a SceneGeometry,
    pub(super) targets: &'a SurfaceTargets,
    /// The camera's frame: every light's frame shares its layout and parity.
    pub(super) camera: &'a FrameResources,
    pub(super) f_table: Option<&'a wgpu::Texture>,
    pub(super) scatter_size: [u32; 2],
}

/// What a light's passes may take from an earlier core's: the shadow map, the frame uniform
/// bound to it and the casters' silhouette edges bound to both (same faces, map size, history).
pub(super) type KeptLight = (ShadowMapPass, FrameResources, Option<Silhouettes>);

/// Whether `map` has `light`'s side and faces (and, when given, history: a pair or one).
pub(super) fn map_fits(map: &ShadowMapPass, light: &Light, history: Option<bool>) -> bool {
    let texture = map.texture.slot(0);
    (texture.width(), texture.depth_or_array_layers()) == (light.shadow_map_size, faces(light))
        && history.is_none_or(|h| map.texture.has_history() == h)
}

/// Shadow-map faces of `light`: a point light's cube has six, a spot's or the sun's map one.
pub(super) fn faces(light: &Light) -> u32 {
    match light.kind {
        LightKind::Spot { .. } | LightKind::Directional { .. } => 1,
        LightKind::Point => 6,
    }
}

impl LightPasses {
    /// Whether these passes can render `light` (the same faces, map size and scattering).
    pub(super) fn fits(&self, light: &Light) -> bool {
        map_fits(&self.shadow_map, light, None) && self.scattering.is_some() == light.volumetric
    }

    /// What a rebuilt core keeps of these passes.
    pub(super) fn into_kept(self) -> KeptLight {
        let silhouettes = self.scattering.and_then(|s| s.volumes).map(|v| v.silhouettes);
        (self.shadow_map, self.frame, silhouettes)
    }

    /// The passes of `light` over `shared` (its shadow map and frame from `kept` when given).
    pub(super) fn new(shared: &Shared<'_>, light: &Light, id: u64, kept: Option<KeptLight>) -> Self {
        let (device, options, geometry) = (shared.device, shared.options, shared.geometry);
        // The targets the temporal mask compares with last frame's keep that frame's too.
        let history = options.method == Method::Adaptive;
        let (shadow_map, mut frame, silhouettes) = kept.unwrap_or_else(|| {
            let shadow_map = ShadowMapPass::new(device, geometry, faces(light), light.shadow_map_size, history);
            let frame = FrameResources::sharing(device, shared.camera, &shadow_map.array_view);
            (shadow_map, frame, None)
        });
        frame.follow(shared.camera);
        let scattering = light.volumetric.then(|| Scattering::new(shared, &frame, &shadow_map, silhouettes));
        let cull = [0, 0, shared.scatter_size[0], shared.scatter_size[1]];
        Self {
            id,
            light: light.clone(),
            constants: None,
            cull,
            zeroed: None,
            reach: None,
            shadow_map,
            frame,
            scattering,
        }
    }

    /// Uploads this light's frame uniform and shadow-map faces when its constant part changed
    /// or its far plane must grow (see [`Core::prepare`]), seen from `view`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn prepare(
        &mut self,
        queue: &wgpu::Queue,
        scene: &Scene,
        light: &Light,
        view_key: &ViewKey,
        view: &View,
        settings: RenderSettings,
        options: &RenderOptions,
        geometry: &SceneGeometry,
    ) {
        self.light = light.clone();
        let key = ConstantsKey::of(scene, light, view_key.clone(), settings);
        let from = reach_origin(scene, light);
        let reach_key = ReachKey::of(scene, light);
        let animated = match &self.reach {
            Some((k, reach)) if *k == reach_key => *reach,
            _ => {
                let reach = animated_reach(scene, from);
                self.reach = Some((reach_key, reach));
                reach
            }
        };
        let statics = geometry.iter().filter(|(_, o)| !o.desc.animated).map(|(_, o)| (o.pose, o.bounds));
        let needed = far_plane(animated.max(static_reach(statics, from)).max(fog_reach(scene, light)));
        // Kept while the objects fit inside it and it is less than twice what they need: an
        // object that went far and came back (or a removed one) shrinks it again, so the frame is
        // what a fresh core would render.
        let light_far = match &self.constants {
            Some(c) if c.key == key && needed <= c.light_far && 2.0 * needed >= c.light_far => c.light_far,
            _ => needed,
        };
        if self.constants.as_ref().is_none_or(|c| c.key != key || c.light_far != light_far) {
            let (size, scale) = (options.size, options.scatter_scale.divisor());
            let grid = [size[0].div_ceil(scale), size[1].div_ceil(scale)];
            // Culled on the compute forms only (the froxel grid and the stencil-tested fragment
            // form compute every pixel).
            let culls = options.cull_lights
                && options.method != Method::Froxel
                && !(options.method == Method::Adaptive && options.masked_pass == MaskedPass::Stencil);
            self.cull = if culls { cull_rect(scene, light, view, size, scale) } else { [0, 0, grid[0], grid[1]] };
            let uniform = FrameUniform::new(scene, light, view, &settings, size, scale, light_far).with_cull(self.cull);
            self.frame.update(queue, &uniform);
            let faces = light_faces_to(scene, light, light_far).0;
            self.constants = Some(FrameConstants { key, light_far, faces });
        }
        self.frame.advance();
    }

    /// What this light's history must belong to for the frame prepared.
    pub(super) fn history_key(&self) -> HistoryKey {
        let c = self.constants.as_ref().expect("prepared");
        c.key.history(c.light_far)
    }

    /// Forgets the temporal history: its next adaptive frame is a full recompute.
    pub(super) fn reset_history(&mut self) {
        if let Some(s) = &mut self.scattering {
            if let Some(t) = &mut s.temporal {
                t.history = None;
            }
            if let Some(f) = &mut s.froxel {
                f.history = None;
            }
        }
    }
}

impl Scattering {
    fn new(
        shared: &Shared<'_>,
        frame: &FrameResources,
        shadow_map: &ShadowMapPass,
        silhouettes: Option<Silhouettes>,
    ) -> Self {
        let (device, options, geometry, targets) = (shared.device, shared.options, shared.geometry, shared.targets);
        let (size, scatter_size) = (options.size, shared.scatter_size);
        let history = options.method == Method::Adaptive;
        let tiles_layout = compute::tiles_layout(device);
        let method = options.scattering_method();
        let filter = options.shadow_filter();
        let volumes = (method == Method::Hybrid)
            .then(|| Box::new(ShadowVolumePass::new(device, frame, geometry, silhouettes, size, history)));
        // With history (adaptive over analytic) the hierarchy is a pair, as the shadow map is.
        let depth_bounds = (method == Method::Analytic).then(|| DepthBounds::new(device, &shadow_map.texture));
        let f_table =
            || shared.f_table.expect("made for the hybrid and analytic methods").create_view(&Default::default());
        let scatter = match (&volumes, &depth_bounds) {
            (_, Some(bounds)) => {
                let inputs = ScatterInputs::Analytic(AnalyticInputs {
                    surface: &targets.view,
                    f_table: &f_table(),
                    depth_bounds: bounds.view(),
                });
                ScatterPass::new(device, frame, &inputs, &tiles_layout, scatter_size, false, filter)
            }
            // The froxel method writes the naive pass's target (its own passes do the work).
            (None, None) if options.method != Method::Raymarch => {
                let inputs = ScatterInputs::Naive { surface: &targets.view };
                ScatterPass::new(device, frame, &inputs, &tiles_layout, scatter_size, false, filter)
            }
            (None, None) => {
                let inputs = ScatterInputs::Raymarch { surface: &targets.view };
                ScatterPass::new(device, frame, &inputs, &tiles_layout, scatter_size, false, filter)
            }
            (Some(volumes), None) => {
                let inputs = ScatterInputs::Hybrid(HybridInputs {
                    surface: &targets.view,
                    front: volumes.front_view(),
                    back: volumes.back_view(),
                    f_table: &f_table(),
                });
                let stencilled = history && options.masked_pass == MaskedPass::Stencil;
                ScatterPass::new(device, frame, &inputs, &tiles_layout, scatter_size, stencilled, filter)
            }
        };
        let temporal = history.then(|| {
            // The thesis mask exists over hybrid only (validate refuses it over analytic).
            let thesis = volumes
                .as_ref()
                .filter(|_| options.mask == MaskKind::Thesis)
                .map(|volumes| ThesisMaskPass::new(device, frame, geometry, volumes, size));
            let inputs = MaskInputs {
                surface: &targets.texture,
                distances: volumes.as_ref().map(|v| (&v.front, &v.back)),
                hierarchy: depth_bounds.as_ref().map(|b| b.pyramid()),
                shadow_map: &shadow_map.texture,
                thesis: thesis.as_ref().map(|t| t.view()),
            };
            let mask = TemporalMask::new(device, frame, &tiles_layout, &inputs, scatter_size, filter);
            let stencil = (options.masked_pass == MaskedPass::Stencil)
                .then(|| StencilPass::new(device, frame, mask.tile_flags(), scatter_size));
            Temporal { mask, stencil, thesis, history: None, frames_since_full: 0, warmed: false }
        });
        let froxel = (options.method == Method::Froxel).then(|| Froxel {
            pass: FroxelPass::new(device, frame, &targets.view, &scatter.view, size, scatter_size, options.froxel),
            history: None,
        });
        Self { volumes, depth_bounds, scatter, temporal, froxel }
    }
}

/// A tile's side on the scattering grid: the cull rectangle's margin and alignment.
const CULL_TILE: i64 = 8;

/// The rectangle `[x0, y0, x1, y1)` of the scattering grid (of an image of `size` at scatter
/// scale `scale`) outside which every ray from `view` misses `light`'s lit region: a spot's cone
/// inside the fog box, a point or directional light's fog box. Conservative: the region's
/// bounding box projected through the rays' own basis, widened by a tile each side and
/// aligned to tiles; the whole grid without a fog box (the light reaches to infinity), with the
/// eye inside the region's box or a corner of it behind the eye; empty for a spot whose cone
/// misses the box. Outside it the light's integrand is exactly zero on every ray (each method
/// clips its rays to the fog box and to the cone), so culling changes no bit.
pub(super) fn cull_rect(scene: &Scene, light: &Light, view: &View, size: [u32; 2], scale: u32) -> [u32; 4] {
    let grid = [size[0].div_ceil(scale), size[1].div_ceil(scale)];
    let whole = [0, 0, grid[0], grid[1]];
    let Some(bounds) = scene.medium.bounds else { return whole };
    let (mut lo, mut hi) = (bounds.min, bounds.max);
    if let LightKind::Spot { target, cutoff_deg } = light.kind {
        // The cone inside the box lies within the cone cut at the box's farthest axial reach L:
        // the apex and the cap disc of radius L·tan(cutoff) at apex + axis·L.
        let axis = (target - light.position).normalize();
        let corners = crate::light::box_corners(lo, hi);
        let reach = corners.iter().map(|c| (*c - light.position).dot(axis)).fold(f32::MIN, f32::max);
        if reach <= 0.0 {
            return [0, 0, 0, 0];
        }
        let centre = light.position + axis * reach;
        let radius = reach * cutoff_deg.to_radians().tan();
        let extent = (glam::Vec3::ONE - axis * axis).max(glam::Vec3::ZERO).powf(0.5) * radius;
        let (cone_lo, cone_hi) = ((centre - extent).min(light.position), (centre + extent).max(light.position));
        lo = lo.max(cone_lo);
        hi = hi.min(cone_hi);
        if lo.cmpgt(hi).any() {
            return [0, 0, 0, 0];
        }
    }
    project_box(lo, hi, view, size, scale).unwrap_or(whole)
}

/// The scattering-grid rectangle `[x0, y0, x1, y1)` (an image of `size` at scatter scale
/// `scale`) holding every ray from `view` that can meet the box `[lo, hi]`, widened by a tile
/// each side (and the box by a thousandth and a centimetre, against rounding) and aligned to
/// tiles; `None` when it cannot be bounded (the eye inside the box, a corner behind the eye).
pub(super) fn project_box(lo: glam::Vec3, hi: glam::Vec3, view: &View, size: [u32; 2], scale: u32) -> Option<[u32; 4]> {
    let grid = [size[0].div_ceil(scale), size[1].div_ceil(scale)];
    let pad = (hi - lo) * 1e-3 + glam::Vec3::splat(0.01);
    let (lo, hi) = (lo - pad, hi + pad);
    if view.eye.cmpge(lo).all() && view.eye.cmple(hi).all() {
        return None;
    }
    // Through the rays' basis: the ray through NDC (x, y) points along x·x' + y·y' + forward.
    let [bx, by, bf] = view.ray_basis;
    let to_basis = glam::Mat3::from_cols(bx, by, bf).inverse();
    let (mut ndc_lo, mut ndc_hi) = (glam::Vec2::splat(f32::MAX), glam::Vec2::splat(f32::MIN));
    for c in crate::light::box_corners(lo, hi) {
        let v = to_basis * (c - view.eye);
        if !v.is_finite() || v.z <= 1e-4 * (c - view.eye).length() {
            return None;
        }
        let ndc = glam::Vec2::new(v.x / v.z, v.y / v.z);
        ndc_lo = ndc_lo.min(ndc);
        ndc_hi = ndc_hi.max(ndc);
    }
    // NDC to full-resolution pixels (x right, y down), then to the scattering pixels whose ray
    // (at full-resolution pixel i·s + s/2) can fall inside, a tile wider each side.
    let (w, h, s) = (size[0] as f32, size[1] as f32, scale as f32);
    let px = [(ndc_lo.x + 1.0) * 0.5 * w, (ndc_hi.x + 1.0) * 0.5 * w];
    let py = [(1.0 - ndc_hi.y) * 0.5 * h, (1.0 - ndc_lo.y) * 0.5 * h];
    let first = |p: f32| ((p - s) / s).floor().clamp(-1e6, 1e6) as i64;
    let last = |p: f32| (p / s).ceil().clamp(-1e6, 1e6) as i64 + 1;
    let align_down = |v: i64| (v - CULL_TILE).div_euclid(CULL_TILE) * CULL_TILE;
    let align_up = |v: i64| (v + CULL_TILE + CULL_TILE - 1).div_euclid(CULL_TILE) * CULL_TILE;
    let clamp = |v: i64, n: u32| v.clamp(0, n as i64) as u32;
    let rect = [
        clamp(align_down(first(px[0])), grid[0]),
        clamp(align_down(first(py[0])), grid[1]),
        clamp(align_up(last(px[1])), grid[0]),
        clamp(align_up(last(py[1])), grid[1]),
    ];
    if rect[2] <= rect[0] || rect[3] <= rect[1] {
        return Some([0, 0, 0, 0]);
    }
    Some(rect)
}

/// Whether the box `[lo, hi]` lies outside every face of `faces` (clip-from-world matrices of a
/// shadow map, wgpu depth range): all its corners beyond one plane of each face's frustum. Such a
/// box draws nothing into the map.
pub(super) fn outside_faces(lo: glam::Vec3, hi: glam::Vec3, faces: &[glam::Mat4]) -> bool {
    faces.iter().all(|face| {
        let clip = crate::light::box_corners(lo, hi).map(|c| *face * c.extend(1.0));
        let planes: [fn(glam::Vec4) -> f32; 6] =
            [|c| c.w + c.x, |c| c.w - c.x, |c| c.w + c.y, |c| c.w - c.y, |c| c.z, |c| c.w - c.z];
        planes.iter().any(|plane| clip.iter().all(|&c| plane(c) < 0.0))
    })
}

/// Whether two rectangles `[x0, y0, x1, y1)` overlap.
pub(super) fn overlaps(a: [u32; 4], b: [u32; 4]) -> bool {
    a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3]
}
