"""Local chat / vision-language model backend through transformers.

Any model directory with a chat template that renders tools (Qwen2.5, Qwen3, Qwen3-VL, Hermes,
Llama 3.1, ...): the prompt is built with ``apply_chat_template(messages, tools=...,
add_generation_prompt=True)``, generation is greedy, and the new text is parsed for Hermes-style
``<tool_call>`` blocks (and the other formats :mod:`core.vlm.toolcall` knows). When the directory
holds a processor with an image processor and the observation has an image, the image is passed in
the message content.
"""

from __future__ import annotations

from pathlib import Path

from core.vlm.llm import ChatReasoner
from core.vlm.reasoner import ReasonerError
from core.vlm.toolcall import ParsedOutput, parse_tool_calls

__all__ = ["TransformersReasoner"]


class TransformersReasoner(ChatReasoner):
    """Reasoner backed by a local transformers model (loaded lazily, once).

    Parameters
    ----------
    model_path : str
        A directory holding the model, its tokenizer (with a chat template) and optionally a
        processor.
    max_new_tokens : int
    retries : int
    device : str
    """

    name = "transformers"

    def __init__(self, model_path: str, max_new_tokens: int = 256, retries: int = 2,
                 device: str = "cpu") -> None:
        super().__init__(retries=retries)
        self.model_path = str(model_path)
        if not Path(self.model_path).is_dir():
            raise ReasonerError(f"model directory {self.model_path!r} does not exist")
        self.max_new_tokens = int(max_new_tokens)
        self.device = device
        self._model = None
        self._tokenizer = None
        self._processor = None
        self.last_prompt: str = ""
        self.last_output: str = ""

    def load(self) -> None:
        """Load tokenizer, processor (if any) and model."""
        if self._model is not None:
            return
        import transformers as tf
        try:
            self._tokenizer = tf.AutoTokenizer.from_pretrained(self.model_path)
            config = tf.AutoConfig.from_pretrained(self.model_path)
            if getattr(config, "vision_config", None) is not None:
                self._processor = tf.AutoProcessor.from_pretrained(self.model_path)
                self._model = tf.AutoModelForImageTextToText.from_pretrained(self.model_path)
            else:
                self._model = tf.AutoModelForCausalLM.from_pretrained(self.model_path)
        except (OSError, ValueError, KeyError) as exc:
            raise ReasonerError(f"{self.model_path}: cannot load the model ({exc})") from exc
        if not getattr(self._tokenizer, "chat_template", None):
            raise ReasonerError(f"{self.model_path}: the tokenizer has no chat template")
        self._model.to(self.device).eval()

    def _messages(self, messages: list[dict], vision: bool) -> list[dict]:
        out = []
        for m in messages:
            if vision:
                content = [{"type": "text", "text": m["content"]}]
                if m.get("image"):
                    content.insert(0, {"type": "image", "path": m["image"]})
                out.append({"role": m["role"], "content": content})
            else:
                out.append({"role": m["role"], "content": m["content"]})
        return out

    def _complete(self, messages: list[dict], tools: list[dict]) -> ParsedOutput:
        import torch
        self.load()
        vision = self._processor is not None and any(m.get("image") for m in messages)
        source = self._processor if vision else self._tokenizer
        msgs = self._messages(messages, vision)
        self.last_prompt = source.apply_chat_template(msgs, tools=tools, tokenize=False,
                                                      add_generation_prompt=True)
        inputs = source.apply_chat_template(msgs, tools=tools, add_generation_prompt=True,
                                            tokenize=True, return_dict=True, return_tensors="pt")
        inputs = {k: v.to(self.device) for k, v in inputs.items()}
        n = inputs["input_ids"].shape[1]
        pad = self._tokenizer.pad_token_id
        if pad is None:
            pad = self._tokenizer.eos_token_id
        with torch.no_grad():
            out = self._model.generate(**inputs, max_new_tokens=self.max_new_tokens,
                                       do_sample=False, pad_token_id=pad)
        text = self._tokenizer.decode(out[0, n:], skip_special_tokens=False)
        for tok in self._tokenizer.all_special_tokens:
            if "tool_call" not in tok:
                text = text.replace(tok, "")
        self.last_output = text
        return parse_tool_calls(text)
