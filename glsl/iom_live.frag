#version 450
// IOM with empty-space culling (src/render/iom.rs, thesis Sect. 3.4.5): the live-ray count.
// Drawn after each intermediate pass at depth IOM_DEPTH_LIVE, between IOM_DEPTH_DONE and
// IOM_DEPTH_CULLED, with test LESS and no colour or depth writes, inside its own occlusion
// query: it counts the rays not finished, run or culled for the next pass. The main pass's
// own count misses the culled ones, so it cannot stop the frame; this count does (host read,
// or the conditional-rendering predicate). Nothing is shaded.
layout(early_fragment_tests) in;

void main() {}
