"""The transformers backend on tiny models built here: real tokenizer, template, generate, parse.

Two models: a randomly initialised Qwen2 (its output is garbage: the backend must refuse), and a
Qwen2 whose weights are set so that greedy decoding follows a fixed token chain (the next token
depends only on the current one), producing a Hermes tool call through the real code path.
"""

import itertools

import pytest
import torch
from tokenizers import Tokenizer, models, pre_tokenizers
from transformers import PreTrainedTokenizerFast, Qwen2Config, Qwen2ForCausalLM

from core.perception.types import DetectedObject, Observation
from core.vlm.cases import seed_schemas
from core.vlm.reasoner import ReasonerError, make_reasoner

TEMPLATE = (
    "{%- if tools %}<|system|> tools:{%- for t in tools %} {{ t.function.name }} "
    "{{ t.function.parameters | tojson }}{%- endfor %}{%- endif %}"
    "{%- for m in messages %} <|{{ m.role }}|> {{ m.content }}{%- endfor %}"
    "{%- if add_generation_prompt %} <|assistant|>{%- endif %}"
)
SPECIAL = ["<|pad|>", "<|end|>", "<|system|>", "<|user|>", "<|assistant|>", "[UNK]"]


def _chain(objects=("apple", "plate")):
    return ["<tool_call>", '{"name":', '"pick_and_place",', '"arguments":', '{"object":',
            f'"{objects[0]}",', '"target":', f'"{objects[1]}"}}}}', "</tool_call>"]


def _build(tmp_path, chain=None, name="m", template=TEMPLATE):
    words = SPECIAL + _chain() + _chain(("banana", "plate"))[5:6] + ["put", "the", "apple"] \
        + list(chain or [])
    vocab = {w: i for i, w in enumerate(dict.fromkeys(words))}
    tok = Tokenizer(models.WordLevel(vocab=vocab, unk_token="[UNK]"))
    tok.pre_tokenizer = pre_tokenizers.WhitespaceSplit()
    fast = PreTrainedTokenizerFast(tokenizer_object=tok, unk_token="[UNK]", pad_token="<|pad|>",
                                   eos_token="<|end|>", additional_special_tokens=SPECIAL[2:5])
    fast.chat_template = template
    V = len(vocab)
    H = 4 * ((V + 3) // 4)
    cfg = Qwen2Config(vocab_size=V, hidden_size=H, intermediate_size=16, num_hidden_layers=1,
                      num_attention_heads=2, num_key_value_heads=1, max_position_embeddings=4096,
                      tie_word_embeddings=False, eos_token_id=vocab["<|end|>"],
                      pad_token_id=vocab["<|pad|>"])
    torch.manual_seed(0)
    model = Qwen2ForCausalLM(cfg)
    if chain is not None:  # next token = successor of the current one along the chain
        seq = ["<|assistant|>", *chain, "<|end|>"]
        with torch.no_grad():
            model.model.embed_tokens.weight.copy_(torch.eye(V, H))
            for layer in model.model.layers:
                layer.self_attn.o_proj.weight.zero_()
                layer.mlp.down_proj.weight.zero_()
            model.lm_head.weight.zero_()
            for a, b in itertools.pairwise(seq):
                model.lm_head.weight[vocab[b], vocab[a]] = 10.0
    path = tmp_path / name
    fast.save_pretrained(path)
    model.save_pretrained(path)
    return path


@pytest.fixture
def obs():
    return Observation([DetectedObject(lb, [0.5, 0.0, 0.05], [0, 0, 0, 1], [0.05] * 3)
                        for lb in ("apple", "plate", "cracker_box")])


def test_chain_model_tool_call_becomes_a_validated_match(tmp_path, obs):
    r = make_reasoner("transformers", model_path=str(_build(tmp_path, _chain())),
                      max_new_tokens=16)
    res = r.match("put the apple on the plate", obs, seed_schemas())
    assert (res.kind, res.skill, res.bindings) == ("match", "pick_and_place",
                                                   {"object": "apple", "target": "plate"})
    assert "<tool_call>" in r.last_output
    # the prompt came from the real chat template, with the tools and the detected enums
    assert "pick_and_place" in r.last_prompt and "pick_and_pour" in r.last_prompt
    assert '"enum": ["apple", "plate", "cracker_box"]' in r.last_prompt
    assert r.last_prompt.endswith("<|assistant|>")


def test_hallucinated_object_is_rejected_and_refused(tmp_path, obs):
    path = _build(tmp_path, _chain(("banana", "plate")))
    r = make_reasoner("transformers", model_path=str(path), max_new_tokens=16, retries=1)
    res = r.match("put the apple on the plate", obs, seed_schemas())
    assert res.kind == "reply" and res.refused and res.skill is None
    assert "'banana' is not a detected object" in res.reason
    assert "rejected" in r.last_prompt  # the retry told the model why


def test_random_model_output_is_refused(tmp_path, obs):
    r = make_reasoner("transformers", model_path=str(_build(tmp_path)), max_new_tokens=8,
                      retries=0)
    res = r.match("put the apple on the plate", obs, seed_schemas())
    assert res.kind == "reply" and res.refused
    assert "no tool call" in res.reason or "malformed" in res.reason


def test_missing_model_directory(tmp_path):
    with pytest.raises(ReasonerError, match="does not exist"):
        make_reasoner("transformers", model_path=str(tmp_path / "nope"))
