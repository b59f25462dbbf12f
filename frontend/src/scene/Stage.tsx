/**
 * Lights and a ground around the scene's own floor (MuJoCo z = 0 is y = 0 here); nothing is fetched.
 * One shadow-casting light over the work area: shadows are the depth cue that tells where the hand is.
 */
export function Stage() {
  return (
    <>
      <color attach="background" args={['#d9e0e8']} />
      <fog attach="fog" args={['#d9e0e8', 5, 14]} />
      <hemisphereLight args={['#ffffff', '#7d838c', 1.3]} />
      <directionalLight
        position={[-0.8, 3, 0.9]}
        intensity={2.4}
        castShadow
        shadow-mapSize={[1024, 1024]}
        shadow-bias={-0.0004}
        shadow-normalBias={0.02}
        shadow-camera-left={-1.2}
        shadow-camera-right={1.2}
        shadow-camera-top={1.2}
        shadow-camera-bottom={-1.2}
        shadow-camera-near={0.5}
        shadow-camera-far={6}
      />
      <directionalLight position={[2, 1.5, -2]} intensity={0.5} />
      <mesh name="ground" rotation={[-Math.PI / 2, 0, 0]} position={[0, -0.004, 0]} receiveShadow>
        <circleGeometry args={[12, 64]} />
        <meshStandardMaterial color="#aab0b8" roughness={0.95} />
      </mesh>
      <gridHelper args={[12, 24, '#8d949e', '#9ea5ae']} position={[0, -0.003, 0]} />
    </>
  );
}
