//! The pair graph a run's networks run on, chosen over the room's photos.

use super::*;

/// The pair graph `graph` stands for over the room's photos, checked to be connected;
/// [`PairGraph::Similar`] (and [`PairGraph::Auto`] above
/// [`crate::model::AUTO_COMPLETE_MAX_VIEWS`] photos) compares the photos' descriptors.
pub fn choose_pair_graph(room: &RoomInput, graph: PairGraph) -> Result<GraphChoice> {
    choose_pair_graph_with(room, graph, None)
}

/// [`choose_pair_graph`] comparing `descriptors` (one per photo: the pointmap encoder's
/// tokens, [`crate::infer::onnx::pointmap::OnnxPointmapNetwork::encode_and_describe`])
/// instead of the photos' pixels, when given.
pub fn choose_pair_graph_with(
    room: &RoomInput,
    graph: PairGraph,
    descriptors: Option<&[crate::infer::descriptor::PhotoDescriptor]>,
) -> Result<GraphChoice> {
    let n = room.views.len();
    let similarity = match (graph.resolve_for_photos(n), descriptors) {
        (PairGraph::Similar(_), Some(given)) => {
            if given.len() != n {
                return Err(Error::Invalid(format!(
                    "room {}: {} photo descriptors for {n} photos",
                    room.name,
                    given.len()
                )));
            }
            Some(crate::infer::descriptor::similarities(given)?)
        }
        (PairGraph::Similar(_), None) => {
            let descriptors: Vec<_> = room
                .views
                .par_iter()
                .map(|v| crate::infer::descriptor::describe_photo(&v.image))
                .collect();
            Some(crate::infer::descriptor::similarities(&descriptors)?)
        }
        _ => None,
    };
    graph
        .choose(n, similarity.as_deref())
        .map_err(|e| Error::Invalid(format!("room {}: {e}", room.name)))
}
