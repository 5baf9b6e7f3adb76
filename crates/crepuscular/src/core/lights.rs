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
        let map = self.shadow_map.texture.slot(0);
        (map.width(), map.depth_or_array_layers()) == (light.shadow_map_size, faces(light))
            && self.scattering.is_some() == light.volumetric
    }

    /// Whether its shadow map and frame can be kept by a core with history `history`.
    pub(super) fn keeps_map(&self, light: &Light, history: bool) -> bool {
        let map = self.shadow_map.texture.slot(0);
        self.shadow_map.texture.has_history() == history
            && (map.width(), map.depth_or_array_layers()) == (light.shadow_map_size, faces(light))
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
        Self { id, light: light.clone(), constants: None, reach: None, shadow_map, frame, scattering }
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
            let uniform = FrameUniform::new(scene, light, view, &settings, size, scale, light_far);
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
