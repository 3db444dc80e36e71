<!-- sepmj render-only scene: what the video draws around the vehicle, never the
     physics (in a subfolder, since every mjcf/*.xml is a vehicle scene).
     sepmj.views.video.scene adds the stages as mocap bodies (their
     visual geoms copied from the compiled vehicle), the canopy mesh and named
     placeholder geoms for the drawn extras (group 5, never drawn themselves).
     No skybox: software GL pays ~25% of a frame to texture it, so the renderer
     paints the sky gradient into the background pixels itself. -->
<mujoco model="sepmj-render">
  <compiler angle="radian"/>
  <!-- Extent 10 m sets the near plane (znear x extent = 5 cm) and fog distances. -->
  <statistic extent="10" center="0 0 0"/>
  <visual>
    <global offwidth="1280" offheight="720" fovy="45"/>
    <!-- No multisampling and no shadow map: software GL (llvmpipe) pays for both per
         pixel, and a shadow 600 m below the stages shows nothing. -->
    <quality shadowsize="0" offsamples="0" numslices="24" numstacks="12"/>
    <map znear="0.005" zfar="6000" fogstart="150" fogend="4000"/>
    <rgba fog="0.78 0.85 0.93 1" haze="0.82 0.88 0.95 1"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.45 0.45 0.45" specular="0.1 0.1 0.1"/>
  </visual>
  <asset>
    <!-- Fields 100 m square (a 2x2 checker per 200 m tile), with field edges. -->
    <texture name="fields" type="2d" builtin="checker" rgb1="0.70 0.78 0.48"
             rgb2="0.61 0.70 0.41" mark="edge" markrgb="0.80 0.76 0.62"
             width="512" height="512"/>
    <material name="ground" texture="fields" texuniform="true" texrepeat="0.005 0.005"
              reflectance="0" specular="0" shininess="0"/>
  </asset>
  <worldbody>
    <light name="sun" directional="true" castshadow="false" pos="0 0 1" dir="0.3 0.5 -1"
           diffuse="0.75 0.75 0.7" ambient="0.2 0.2 0.2" specular="0.2 0.2 0.2"/>
    <!-- Third size: the rendering grid spacing; coarse, or software GL draws
         millions of quads. The texture, not the grid, shows the fields. -->
    <geom name="ground" type="plane" size="60000 60000 2000" material="ground"
          contype="0" conaffinity="0"/>
  </worldbody>
</mujoco>
