//! A camera with Bevy's default 4x MSAA against one without, on a scene whose surfaces fill the
//! view (a floor, a wall and a box in a spot light's cone): the plugin resolves sample 0 of the
//! multisampled depth for crepuscular, so `ds`, and with it `Lsctr`, must agree with the
//! single-sampled camera's up to where sample 0 sits in its pixel.

mod common;

use bevy::camera::visibility::RenderLayers;
use bevy::light::{FogVolume, VolumetricFog, VolumetricLight};
use bevy::prelude::*;
use bevy::render::view::Msaa;
use bevy::render::RenderApp;

use bevy_crepuscular::readback::read_lsctr;
use common::{headless_app, mean_relative, spawn_camera, spawn_camera_msaa};

#[test]
fn an_msaa_camera_sees_the_same_shafts_as_a_single_sampled_one() {
    let mut app = headless_app();
    let fog = || VolumetricFog { ambient_intensity: 0.0, ..default() };
    let single = spawn_camera(&mut app, fog());
    let multi = spawn_camera_msaa(&mut app, Msaa::Sample4, fog());
    // A camera on another render layer: Bevy draws none of the meshes for it (its depth is all
    // far plane) while they still cast our shadows: what the others would show without depth.
    let blind = spawn_camera(&mut app, (fog(), RenderLayers::layer(1)));
    let world = app.world_mut();
    let (floor, wall, cube) = {
        let mut meshes = world.resource_mut::<Assets<Mesh>>();
        (
            meshes.add(Plane3d::default().mesh().size(20.0, 20.0)),
            meshes.add(Cuboid::new(20.0, 10.0, 0.2)),
            meshes.add(Cuboid::new(1.0, 1.0, 1.0)),
        )
    };
    let grey = world.resource_mut::<Assets<StandardMaterial>>().add(StandardMaterial::default());
    for (mesh, at) in [
        (floor, Transform::from_xyz(0.0, -0.5, 0.0)),
        (wall, Transform::from_xyz(0.0, 4.0, -4.0)),
        (cube, Transform::from_xyz(0.5, 2.5, 0.0)),
    ] {
        world.spawn((Mesh3d(mesh), MeshMaterial3d(grey.clone()), at));
    }
    world.spawn((
        SpotLight { intensity: 60_000.0, outer_angle: 0.6, inner_angle: 0.0, ..default() },
        Transform::from_xyz(0.0, 7.0, 0.0).looking_at(Vec3::new(0.0, 0.0, 0.0), Vec3::Z),
        VolumetricLight,
    ));
    world.spawn((
        FogVolume { density_factor: 0.5, absorption: 0.04, scattering: 0.3, scattering_asymmetry: 0.0, ..default() },
        Transform::from_xyz(0.0, 3.0, 0.0).with_scale(Vec3::new(12.0, 10.0, 10.0)),
    ));
    // Bevy's PBR pipelines compile in the background: frames go on until the surfaces end
    // the rays (the whole frame's in-scattering more than 0.5 % from the blind camera's).
    let mut frames = 0;
    loop {
        app.update();
        frames += 1;
        let render = app.sub_app(RenderApp).world();
        let seen = read_lsctr(render, single).expect("the single-sampled camera drew").0;
        let far = read_lsctr(render, blind).expect("the blind camera drew").0;
        assert!(far.iter().any(|p| p[0] > 0.0), "no in-scattering at all");
        // Measured: 0 until the pipelines are ready, then 1.5 % (the rays that the floor, the
        // wall and the box end before the cone's far side).
        if mean_relative(&far, &seen) > 0.005 {
            break;
        }
        assert!(frames < 300, "Bevy's surfaces never reached its depth buffer in {frames} frames");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    // One more frame, for both cameras to have drawn the surfaces.
    app.update();
    let render = app.sub_app(RenderApp).world();
    let a = read_lsctr(render, single).expect("drew").0;
    let (b, _) = read_lsctr(render, multi).expect("the MSAA camera drew");
    let err = mean_relative(&b, &a);
    let differing = a.iter().zip(&b).filter(|(p, q)| p != q).count();
    eprintln!("surfaces in Bevy's depth after {frames} frames");
    eprintln!("MSAA vs single-sampled: mean relative {err:.2e}, {differing} of {} pixels differ", a.len());
    // Sample 0 of Bevy's 4x pattern sits (−1/8, −3/8) of a pixel from its centre: on the
    // floor and the wall `ds` moves by a fraction of a pixel's footprint and at silhouettes a
    // pixel may take the other surface. Both are small against the frame (a wrong texel, a
    // flipped row or an unresolved depth would be tens of per cent).
    assert!(err <= 5e-3, "the MSAA camera's Lsctr is {err:.2e} (mean relative) from the single-sampled one's");
}
