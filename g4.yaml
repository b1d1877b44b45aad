kind: bt
name: g4
leaves:
  Go: {drive: {linear: 0.2, angular: 0}, success: t > 1}
subtrees:
  Inner: {type: sequence, name: inner, children: [Go]}
  Outer: {subtree: Inner}
tree: {type: sequence, name: root, children: [{subtree: Outer}]}
