// meshmatch — part-based shape spaces and assembly layouts as JSON (what `meshmatch ensemble
// --parts` writes as DIR/parts_model.json and `meshmatch synthesize` reads).
//
// parts_model.json: {"format": "meshmatch-parts-1", "scale": s,
//   "types": [{"type", "vertices": [x,y,z,…] (the mean), "faces": [a,b,c,…], "sigma": […],
//              "modes": [[x,y,z,…] per mode], "weights": […], "sites": [{"vertices": […], "neighbour"}]}
//             or null for an absent type],
//   "docks": [{"type_a","site_a","type_b","site_b","shapes":[…],"a_on_b":[…],"b_on_a":[…]}],
//   "inputs": [{"types": […], "docks": [[ta,sa,tb,sb],…], "coefficients": [[…] per type]}]}
//
// A layout: {"input": K (optional: start from input K's parts, docks and coefficients),
//   "parts": [{"type": t, "params": [λ/σ, …]}] (replaces the parts when given),
//   "docks": [{"a": part, "site_a": s, "b": part, "site_b": t}] (replaces the docks when given),
//   "replace": [{"part": i, "type": t}] (swap a part's type, keeping its docks; the new type's
//              site at each dock is the one the docking rules allow there, Usage error when
//              none or several),
//   "params": {"P": [λ/σ, …]} (part P's parameters, over the parts'),
//   "handles": [{"part": i, "vertex": v, "position": [x, y, z]}]}  (in the model's units × scale)
// Parse error for malformed JSON or fields of the wrong kind; Usage error for a layout that
// does not fit the model.
#pragma once

#include <string>

#include <meshmatch/ensemble/part_synthesis.h>

namespace meshmatch {

std::string part_space_to_json(const PartShapeSpace& space);
PartShapeSpace part_space_from_json(const std::string& text);

// The layout's assembly; handles (in the output units) go into options->handles when given.
Assembly assembly_from_json(const std::string& text, const PartShapeSpace& space, SynthesisOptions* options = nullptr);
std::string assembly_to_json(const Assembly& assembly);

}  // namespace meshmatch
