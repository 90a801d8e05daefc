// The annotation page's cue lane: registered before the page's own module makes its layers.

import { registerLayer } from "../annotator/layers.js";
import { CueLane } from "./cue-lane.js";

registerLayer("cue", (page) => new CueLane(page));
