// The pending question of a spoken command (core/confirmation.h): "Did you say execute
// action?" with YES and NO buttons, shown while GET /api/state (and every "state"
// event) has a "question"; a click answers it with POST /api/answer, as saying YES or
// NO would. Only spoken commands are asked back; the page's own buttons never are.

let box = null;

function ensureBox() {
  if (box) return box;
  box = document.createElement('section');
  box.id = 'question';
  box.hidden = true;
  box.setAttribute('role', 'alertdialog');
  box.setAttribute('aria-live', 'assertive');
  const text = document.createElement('div');
  text.className = 'question-text';
  const row = document.createElement('div');
  row.className = 'row';
  for (const answer of ['yes', 'no']) {
    const b = document.createElement('button');
    b.id = 'answer-' + answer;
    b.textContent = answer.toUpperCase();
    b.dataset.answer = answer;
    row.appendChild(b);
  }
  box.append(text, row);
  const panel = document.getElementById('panel');
  const heading = panel.querySelector('h1');
  if (heading) heading.after(box); else panel.prepend(box);
  return box;
}

// Shows `question` ({command, sentence}, or null/undefined: hides the box); `answer`
// is called with 'yes' or 'no' when a button is clicked.
export function showQuestion(question, answer) {
  const b = ensureBox();
  b.hidden = !question;
  if (!question) return;
  b.dataset.command = question.command;
  b.querySelector('.question-text').textContent = question.sentence;
  for (const button of b.querySelectorAll('button')) {
    button.onclick = () => {
      for (const x of b.querySelectorAll('button')) x.disabled = true;
      Promise.resolve(answer(button.dataset.answer)).finally(() => {
        for (const x of b.querySelectorAll('button')) x.disabled = false;
      });
    };
  }
}
