"""Headless video of a separation: MuJoCo's Renderer, a render-only scene, an overlay.

Modules, in the order a frame is made:

- gl: the headless GL backend, chosen before MuJoCo is imported;
- timeline: what to render (RenderSpec), the frame clock, events, one traced Run;
- scene: the render-only model (sky, ground, the stages as mocap bodies);
- canopy: parachute geometry from S*C_D; extras: the scene geoms drawn per frame;
- framing: the wide view and the close-ups; layout: where each goes on the frame;
- hud, overlay: the 2-D overlay; compose: frames and segmentation of one run or two;
- encode: MP4 and GIF.

`sepmj.views.render` is the face other modules import.
"""
