<!-- The default training scene: the arena plus the training block (mjcf/objects/block.xml).
     View it with: python -m mujoco.viewer --mjcf mjcf/scene.xml
     pushjax.scene.build_scene() builds the same scene programmatically for any object file,
     adding the free joint, contact bits and pusher/object contact sensors. -->
<mujoco model="pushjax_scene">
  <include file="arena.xml"/>
  <include file="objects/block.xml"/>
</mujoco>
